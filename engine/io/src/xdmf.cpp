#include "xdmf.hpp"

#include <algorithm>
#include <limits>
#include <sstream>

#include "powderdem/io/files.hpp"

namespace powderdem::io {

namespace {

std::string escape_xml(std::string_view text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

void write_data_item(std::ostream& xml, const std::string& h5_file_name, const std::string& dataset,
                     std::int64_t rows, int components, Number number) {
  xml << "          <DataItem Format=\"HDF\" Dimensions=\"" << rows;
  if (components > 1) xml << ' ' << components;
  switch (number) {
    case Number::kFloat64: xml << "\" NumberType=\"Float\" Precision=\"8\">"; break;
    case Number::kInt32: xml << "\" NumberType=\"Int\" Precision=\"4\">"; break;
    case Number::kInt64: xml << "\" NumberType=\"Int\" Precision=\"8\">"; break;
  }
  xml << escape_xml(h5_file_name) << ':' << dataset << "</DataItem>\n";
}

// One snapshot as a grid of points: the group's `fields`, the first being the positions.
template <std::size_t N>
void write_grid(std::ostream& xml, const std::string& name, double time_s, const std::string& group,
                std::int64_t count, const std::array<SnapshotField, N>& fields,
                const std::string& h5_file_name) {
  xml << "      <Grid Name=\"" << name << "\" GridType=\"Uniform\">\n"
      << "        <Time Value=\"" << time_s << "\"/>\n"
      << "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << count
      << "\" NodesPerElement=\"1\">\n";
  write_data_item(xml, h5_file_name, polyvertex_dataset(count), count, 1, Number::kInt32);
  xml << "        </Topology>\n"
      << "        <Geometry GeometryType=\"XYZ\">\n";
  write_data_item(xml, h5_file_name, group + '/' + std::string(fields[0].name), count, 3,
                  fields[0].number);
  xml << "        </Geometry>\n";
  for (std::size_t f = 1; f < N; ++f) {
    const SnapshotField& field = fields[f];
    if (field.components != 1 && field.components != 3) continue;
    xml << "        <Attribute Name=\"" << field.name << "\" AttributeType=\""
        << (field.components == 3 ? "Vector" : "Scalar") << "\" Center=\"Node\">\n";
    write_data_item(xml, h5_file_name, group + '/' + std::string(field.name), count,
                    field.components, field.number);
    xml << "        </Attribute>\n";
  }
  xml << "      </Grid>\n";
}

}  // namespace

std::string polyvertex_dataset(std::int64_t body_count) {
  return "/xdmf/polyvertex_" + std::to_string(body_count);
}

void write_xdmf(const std::filesystem::path& xdmf_path, const std::string& h5_file_name,
                const std::vector<XdmfGrid>& grids) {
  std::ostringstream xml;
  xml.precision(std::numeric_limits<double>::max_digits10);
  xml << "<?xml version=\"1.0\" ?>\n"
      << "<Xdmf Version=\"3.0\">\n"
      << "  <Domain>\n"
      << "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const XdmfGrid& grid : grids) {
    if (grid.body_count == 0) continue;
    write_grid(xml, grid.group.substr(grid.group.rfind('/') + 1), grid.time_s, grid.group,
               grid.body_count, snapshot_field::all, h5_file_name);
  }
  xml << "    </Grid>\n";
  const bool any_spheres =
      std::any_of(grids.begin(), grids.end(), [](const XdmfGrid& g) { return g.sphere_count > 0; });
  if (any_spheres) {
    xml << "    <Grid Name=\"spheres\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (const XdmfGrid& grid : grids) {
      if (grid.sphere_count == 0) continue;
      write_grid(xml, grid.group.substr(grid.group.rfind('/') + 1) + "_spheres", grid.time_s,
                 grid.group + "/spheres", grid.sphere_count, sphere_field::all, h5_file_name);
    }
    xml << "    </Grid>\n";
  }
  xml << "  </Domain>\n"
      << "</Xdmf>\n";

  replace_file(xdmf_path, xml.str());
}

}  // namespace powderdem::io
