// XDMF descriptors (io/xdmf.hpp): the document's frame, one element to a line indented by its
// depth, HDF and XML data items, node attributes, and the elements left open closed by text().
#include "granlift/io/xdmf.hpp"

#include <gtest/gtest.h>

namespace granlift::xdmf {
namespace {

const char *kFrame = "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n";

TEST(Xdmf, AnEmptyDocumentIsTheFrame) {
  EXPECT_EQ(Document().text(), std::string(kFrame) + "<Xdmf Version=\"2.0\">\n <Domain>\n"
                                                     " </Domain>\n</Xdmf>\n");
}

TEST(Xdmf, ElementsNestOneSpaceDeeperAndAreClosedInOrder) {
  Document doc;
  doc.open("Grid", {{"Name", "g"}, {"GridType", "Uniform"}});
  doc.element("Time", {{"Value", "0.5"}});
  doc.open("Geometry", {{"GeometryType", "XYZ"}});
  doc.data({"4 3", "Float", 8, "a.h5", "position"});
  doc.close();
  doc.attribute("id", "Scalar", {"4", "Int", 8, "a.h5", "id"});
  doc.open("DataItem", {{"ItemType", "HyperSlab"}});
  doc.xml_data("3 4", "0 0 0 1");
  const std::string text = doc.text(); // closes DataItem, Grid, Domain, Xdmf
  EXPECT_EQ(text, std::string(kFrame) +
                      "<Xdmf Version=\"2.0\">\n"
                      " <Domain>\n"
                      "  <Grid Name=\"g\" GridType=\"Uniform\">\n"
                      "   <Time Value=\"0.5\"/>\n"
                      "   <Geometry GeometryType=\"XYZ\">\n"
                      "    <DataItem Dimensions=\"4 3\" NumberType=\"Float\" Precision=\"8\" "
                      "Format=\"HDF\">a.h5:/position</DataItem>\n"
                      "   </Geometry>\n"
                      "   <Attribute Name=\"id\" AttributeType=\"Scalar\" Center=\"Node\">\n"
                      "    <DataItem Dimensions=\"4\" NumberType=\"Int\" Precision=\"8\" "
                      "Format=\"HDF\">a.h5:/id</DataItem>\n"
                      "   </Attribute>\n"
                      "   <DataItem ItemType=\"HyperSlab\">\n"
                      "    <DataItem Dimensions=\"3 4\" Format=\"XML\">0 0 0 1</DataItem>\n"
                      "   </DataItem>\n"
                      "  </Grid>\n"
                      " </Domain>\n"
                      "</Xdmf>\n");
  // text() leaves the document open: more can follow.
  doc.close();
  doc.close();
  EXPECT_EQ(doc.text(), text);
}

} // namespace
} // namespace granlift::xdmf
