#include "curves/network_file.h"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "core/errors.h"
#include "curves/edge_path.h"
#include "io/byte_sink.h"
#include "io/mapped_file.h"

namespace scanpaint::curves {
namespace {

using json = nlohmann::ordered_json;

constexpr const char* kFormat = "scanpaint-curves";
constexpr int kVersion = 1;

json curves_position(const Mesh& mesh, std::uint32_t v) {
  const Vec3d p = file_position(mesh, v);
  return json::array({p.x(), p.y(), p.z()});
}

std::uint64_t curves_unsigned(const json& value, const std::filesystem::path& name, const std::string& key) {
  if (!value.is_number_unsigned() && !(value.is_number_integer() && value.get<std::int64_t>() >= 0))
    throw IoError(name, key + ": expected a non-negative integer, got " + value.dump());
  return value.get<std::uint64_t>();
}

}  // namespace

std::string curves_json(const CurveNetwork& network, const Mesh& mesh, const NetworkGraph& graph,
                        std::span<const PatchSummary> patches) {
  json root;
  root["format"] = kFormat;
  root["version"] = kVersion;
  root["mesh"] = {{"vertices", mesh.vertex_count()}, {"faces", mesh.face_count()}};
  json curves = json::array();
  for (const Curve& c : network.curves()) curves.push_back({{"vertices", c.vertices}});
  root["curves"] = std::move(curves);
  json nodes = json::array();
  for (const std::uint32_t v : graph.nodes) nodes.push_back({{"vertex", v}, {"position", curves_position(mesh, v)}});
  root["nodes"] = std::move(nodes);
  json arcs = json::array();
  for (const NetworkArc& a : graph.arcs)
    arcs.push_back({{"from", a.from}, {"to", a.to}, {"vertices", a.vertices}, {"length", chain_length(mesh, a.vertices)}});
  root["arcs"] = std::move(arcs);
  json list = json::array();
  for (const PatchSummary& p : patches) {
    json item = {{"patch", p.patch}, {"faces", p.faces}, {"arcs", p.arcs}, {"quadrilateral", p.quadrilateral}};
    if (p.fit)
      item["fit"] = {{"control_points", {p.fit->control_u, p.fit->control_v}},
                     {"samples", p.fit->samples},
                     {"max_deviation", p.fit->max_deviation},
                     {"rms_deviation", p.fit->rms_deviation}};
    list.push_back(std::move(item));
  }
  root["patches"] = std::move(list);
  return root.dump(1) + "\n";
}

void write_curves_file(const CurveNetwork& network, const Mesh& mesh, const NetworkGraph& graph,
                       std::span<const PatchSummary> patches, const std::filesystem::path& path) {
  io::write_file_atomically(path, curves_json(network, mesh, graph, patches));
}

CurveNetwork parse_curves_json(std::string_view text, const std::filesystem::path& name, const Mesh& mesh,
                               const Topology& topology) {
  json root;
  try {
    root = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    const std::size_t end = std::min<std::size_t>(e.byte == 0 ? 0 : e.byte - 1, text.size());
    const auto line =
        1 + static_cast<std::uint64_t>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(end), '\n'));
    throw IoError(name, std::string("invalid JSON: ") + e.what(), FileLocation{line, std::nullopt});
  } catch (const json::exception& e) {
    throw IoError(name, std::string("invalid JSON: ") + e.what());
  }
  if (!root.is_object()) throw IoError(name, "expected a JSON object");
  if (!root.contains("format") || root["format"] != kFormat)
    throw IoError(name, std::string("not a curve network (\"format\" must be \"") + kFormat + "\")");
  if (!root.contains("version") || !root["version"].is_number_integer() || root["version"].get<std::int64_t>() != kVersion)
    throw IoError(name, "version: expected 1, got " + (root.contains("version") ? root["version"].dump() : "nothing"));
  if (!root.contains("mesh") || !root["mesh"].is_object())
    throw IoError(name, "mesh: expected an object with the mesh's vertex and face counts");
  const json& m = root["mesh"];
  for (const auto& [key, count] : {std::pair<const char*, std::size_t>{"vertices", mesh.vertex_count()},
                                   std::pair<const char*, std::size_t>{"faces", mesh.face_count()}}) {
    if (!m.contains(key)) throw IoError(name, std::string("mesh.") + key + ": missing");
    const std::uint64_t value = curves_unsigned(m[key], name, std::string("mesh.") + key);
    if (value != count)
      throw IoError(name, std::string("made for a mesh of ") + std::to_string(value) + " " + key + "; this mesh has " +
                              std::to_string(count));
  }
  if (!root.contains("curves") || !root["curves"].is_array()) throw IoError(name, "curves: expected an array");
  CurveNetwork network(mesh.vertex_count());
  const json& curves = root["curves"];
  for (std::size_t c = 0; c < curves.size(); ++c) {
    const std::string key = "curves[" + std::to_string(c) + "]";
    if (!curves[c].is_object() || !curves[c].contains("vertices") || !curves[c]["vertices"].is_array())
      throw IoError(name, key + ": expected an object with a \"vertices\" array");
    const json& list = curves[c]["vertices"];
    if (list.size() < 2)
      throw IoError(name, key + ".vertices: " + std::to_string(list.size()) + " vertices (at least two are needed)");
    std::vector<std::uint32_t> chain;
    chain.reserve(list.size());
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string at = key + ".vertices[" + std::to_string(i) + "]";
      const std::uint64_t v = curves_unsigned(list[i], name, at);
      if (v >= mesh.vertex_count())
        throw IoError(name, at + ": vertex " + std::to_string(v) + " out of range (" + std::to_string(mesh.vertex_count()) +
                                " vertices)");
      if (!chain.empty() && !are_neighbours(topology.vertex_vertices, chain.back(), static_cast<std::uint32_t>(v)))
        throw IoError(name, at + ": vertex " + std::to_string(v) + " shares no mesh edge with the one before (" +
                                std::to_string(chain.back()) + ")");
      chain.push_back(static_cast<std::uint32_t>(v));
    }
    network.add_curve_exact(std::move(chain), topology.vertex_vertices);
  }
  return network;
}

CurveNetwork read_curves_file(const std::filesystem::path& path, const Mesh& mesh, const Topology& topology) {
  const io::MappedFile file(path);
  const auto bytes = file.bytes();
  return parse_curves_json(std::string_view(bytes.data(), bytes.size()), path, mesh, topology);
}

}  // namespace scanpaint::curves
