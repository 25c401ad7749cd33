#include "curves/freeform_obj.h"

#include <charconv>

#include "io/byte_sink.h"

namespace scanpaint::curves {
namespace {

// Shortest round-trip text of a double.
void obj_put(std::string& out, double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

void obj_put_vertex(std::string& out, const Vec3d& p) {
  out += "v ";
  obj_put(out, p.x());
  out += ' ';
  obj_put(out, p.y());
  out += ' ';
  obj_put(out, p.z());
  out += '\n';
}

void obj_put_knots(std::string& out, char direction, const std::vector<double>& knots) {
  out += "parm ";
  out += direction;
  for (const double k : knots) {
    out += ' ';
    obj_put(out, k);
  }
  out += '\n';
}

}  // namespace

std::string freeform_obj(const Mesh& mesh, const NetworkGraph& graph, std::span<const NamedSurface> surfaces) {
  std::string out = "# scanpaint curves and surfaces: OBJ free-form geometry (B-splines)\n";
  std::size_t next_vertex = 1;
  for (std::size_t a = 0; a < graph.arcs.size(); ++a) {
    const std::vector<std::uint32_t>& chain = graph.arcs[a].vertices;
    // Degree 1 through the chain's vertices, parameterized by arc length: knots t0 t0 t1 .. t(n-1) t(n-1).
    std::vector<double> at{0.0};
    for (std::size_t i = 1; i < chain.size(); ++i)
      at.push_back(at.back() + (mesh.positions[chain[i]] - mesh.positions[chain[i - 1]]).cast<double>().norm());
    out += "o arc_" + std::to_string(a) + "\n";
    for (const std::uint32_t v : chain) obj_put_vertex(out, file_position(mesh, v));
    out += "cstype bspline\ndeg 1\ncurv ";
    obj_put(out, at.front());
    out += ' ';
    obj_put(out, at.back());
    for (std::size_t i = 0; i < chain.size(); ++i) out += ' ' + std::to_string(next_vertex + i);
    out += '\n';
    std::vector<double> knots{at.front()};
    knots.insert(knots.end(), at.begin(), at.end());
    knots.push_back(at.back());
    obj_put_knots(out, 'u', knots);
    out += "end\n";
    next_vertex += chain.size();
  }
  for (const NamedSurface& named : surfaces) {
    const BSplineSurface& s = named.surface;
    out += "o patch_" + std::to_string(named.patch) + "\n";
    for (const Vec3d& p : s.control) obj_put_vertex(out, p + mesh.global_shift);
    out += "cstype bspline\ndeg " + std::to_string(s.degree_u) + " " + std::to_string(s.degree_v) + "\nsurf ";
    obj_put(out, s.knots_u[static_cast<std::size_t>(s.degree_u)]);
    out += ' ';
    obj_put(out, s.knots_u[static_cast<std::size_t>(s.count_u)]);
    out += ' ';
    obj_put(out, s.knots_v[static_cast<std::size_t>(s.degree_v)]);
    out += ' ';
    obj_put(out, s.knots_v[static_cast<std::size_t>(s.count_v)]);
    for (std::size_t i = 0; i < s.control.size(); ++i) out += ' ' + std::to_string(next_vertex + i);
    out += '\n';
    obj_put_knots(out, 'u', s.knots_u);
    obj_put_knots(out, 'v', s.knots_v);
    out += "end\n";
    next_vertex += s.control.size();
  }
  return out;
}

void write_freeform_obj(const Mesh& mesh, const NetworkGraph& graph, std::span<const NamedSurface> surfaces,
                        const std::filesystem::path& path) {
  io::write_file_atomically(path, freeform_obj(mesh, graph, surfaces));
}

}  // namespace scanpaint::curves
