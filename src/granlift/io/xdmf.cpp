#include "granlift/io/xdmf.hpp"

#include <fmt/format.h>

namespace granlift::xdmf {

namespace {

std::string start_tag(std::string_view tag, Attributes attributes) {
  std::string s = fmt::format("<{}", tag);
  for (const auto &[name, value] : attributes)
    s += fmt::format(" {}=\"{}\"", name, value);
  return s;
}

} // namespace

Document::Document() : text_("<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n") {
  open("Xdmf", {{"Version", "2.0"}});
  open("Domain");
}

void Document::line(std::string_view element) {
  text_.append(open_.size(), ' ');
  text_ += element;
  text_ += '\n';
}

void Document::open(std::string_view tag, Attributes attributes) {
  line(start_tag(tag, attributes) + ">");
  open_.emplace_back(tag);
}

void Document::close() {
  const std::string tag = std::move(open_.back());
  open_.pop_back();
  line(fmt::format("</{}>", tag));
}

void Document::element(std::string_view tag, Attributes attributes) {
  line(start_tag(tag, attributes) + "/>");
}

void Document::data(const HdfData &d) {
  line(fmt::format("<DataItem Dimensions=\"{}\" NumberType=\"{}\" Precision=\"{}\" "
                   "Format=\"HDF\">{}:/{}</DataItem>",
                   d.dimensions, d.number_type, d.precision, d.file, d.dataset));
}

void Document::xml_data(std::string_view dimensions, std::string_view values) {
  line(fmt::format("<DataItem Dimensions=\"{}\" Format=\"XML\">{}</DataItem>", dimensions, values));
}

void Document::attribute(std::string_view name, std::string_view type, const HdfData &d) {
  open("Attribute",
       {{"Name", std::string(name)}, {"AttributeType", std::string(type)}, {"Center", "Node"}});
  data(d);
  close();
}

std::string Document::text() const {
  Document closed = *this;
  while (!closed.open_.empty())
    closed.close();
  return closed.text_;
}

} // namespace granlift::xdmf
