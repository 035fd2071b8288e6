#pragma once
// XDMF 2.0 descriptors of the project's HDF5 files, which ParaView opens: the particle snapshots
// (snapshots.xdmf, io/snapshot) and the coarse-grained fields (fields.xdmf,
// measure/coarse_grain). A Document is written element by element, one to a line, each level
// of nesting indented one space further, inside <Xdmf Version="2.0"> and its <Domain>.
#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace granlift::xdmf {

// An element's attributes in order, each written as name="value" (not escaped: the project's
// names and numbers only).
using Attributes = std::initializer_list<std::pair<std::string_view, std::string>>;

// A dataset of an HDF5 file.
struct HdfData {
  std::string dimensions;  // the shape, slowest axis first: "n", "n 3", "nz ny nx 6"
  std::string number_type; // Float, Int, UChar
  int precision = 8;       // bytes per value
  std::string file;        // the HDF5 file, relative to the .xdmf file's folder
  std::string dataset;     // its name in the file's root group
};

class Document {
public:
  // The XML declaration and the DOCTYPE, and <Xdmf Version="2.0"> and <Domain> opened.
  Document();
  // <tag attributes>, the elements until the matching close() inside it.
  void open(std::string_view tag, Attributes attributes = {});
  // </tag> of the innermost open element.
  void close();
  // <tag attributes/>.
  void element(std::string_view tag, Attributes attributes);
  // <DataItem ... Format="HDF">FILE:/DATASET</DataItem>.
  void data(const HdfData &d);
  // <DataItem Dimensions="dimensions" Format="XML">values</DataItem>.
  void xml_data(std::string_view dimensions, std::string_view values);
  // An attribute on the grid's nodes (type: Scalar, Vector) with its values in `d`.
  void attribute(std::string_view name, std::string_view type, const HdfData &d);
  // The document, with every element still open closed.
  std::string text() const;

private:
  void line(std::string_view element);

  std::string text_;
  std::vector<std::string> open_;
};

} // namespace granlift::xdmf
