#include "core/memory_budget.h"

#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/errors.h"

namespace scanpaint {

std::optional<std::uint64_t> available_memory_bytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  std::uint64_t value_kib = 0;
  std::string unit;
  while (in >> key >> value_kib) {
    std::getline(in, unit);
    if (key == "MemAvailable:") return value_kib * 1024u;
  }
  return std::nullopt;
}

std::uint64_t estimate_paint_bytes(std::uint64_t vertices, std::uint64_t faces) {
  constexpr std::uint64_t kMax = std::numeric_limits<std::uint64_t>::max();
  if (vertices > kMax / kPaintBytesPerVertex || faces > kMax / kPaintBytesPerFace) return kMax;
  const std::uint64_t a = vertices * kPaintBytesPerVertex, b = faces * kPaintBytesPerFace;
  return a > kMax - b ? kMax : a + b;
}

std::string format_bytes(std::uint64_t bytes) {
  char text[64];
  const double b = static_cast<double>(bytes);
  if (b >= 1024.0 * 1024 * 1024)
    std::snprintf(text, sizeof text, "%.1f GiB", b / (1024.0 * 1024 * 1024));
  else if (b >= 1024.0 * 1024)
    std::snprintf(text, sizeof text, "%.0f MiB", b / (1024.0 * 1024));
  else
    std::snprintf(text, sizeof text, "%.0f KiB", b / 1024.0);
  return text;
}

void check_bytes_fit(std::uint64_t bytes, const std::string& what, const std::string& purpose,
                     std::optional<std::uint64_t> available_bytes) {
  if (!available_bytes) available_bytes = available_memory_bytes();
  if (!available_bytes || bytes <= *available_bytes) return;
  throw ResourceLimit(what + ": " + purpose + " needs about " + format_bytes(bytes) + ", but only " +
                      format_bytes(*available_bytes) + " of memory is available");
}

void check_mesh_fits(std::uint64_t vertices, std::uint64_t faces, const std::string& what,
                     std::optional<std::uint64_t> available_bytes) {
  if (!available_bytes) available_bytes = available_memory_bytes();
  if (!available_bytes) return;
  const std::uint64_t needed = estimate_paint_bytes(vertices, faces);
  if (needed > *available_bytes) {
    std::ostringstream out;
    out << what << ": " << vertices << " vertices and " << faces << " faces need about " << format_bytes(needed)
        << " to paint, but only " << format_bytes(*available_bytes) << " of memory is available";
    throw ResourceLimit(out.str());
  }
}

}  // namespace scanpaint
