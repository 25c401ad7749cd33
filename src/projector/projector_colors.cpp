#include "projector/projector_colors.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "core/errors.h"

namespace scanpaint::projector {

namespace {

const std::array<float, 256>& linear_table() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) {
      const double c = i / 255.0;
      t[static_cast<std::size_t>(i)] =
          static_cast<float>(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
    }
    return t;
  }();
  return table;
}

}  // namespace

float srgb_to_linear(std::uint8_t value) { return linear_table()[value]; }

std::uint8_t linear_to_srgb(float linear) {
  if (std::isnan(linear)) return 0;
  const double l = std::clamp(static_cast<double>(linear), 0.0, 1.0);
  const double c = l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1 / 2.4) - 0.055;
  return static_cast<std::uint8_t>(std::lround(std::clamp(c, 0.0, 1.0) * 255.0));
}

Rgba8 projector_color(Rgba8 color, Rgba8 own, const ProjectorColorOptions& options) {
  const bool painted = color.r != own.r || color.g != own.g || color.b != own.b;
  if (options.content == ProjectorContent::paint_only && !painted) return {0, 0, 0, 255};
  if (!options.compensate) return {color.r, color.g, color.b, 255};
  // light = wanted / albedo per channel in linear light, clamped to the projector's range; a black albedo
  // takes full light for any wanted colour but black.
  const auto channel = [](std::uint8_t wanted, std::uint8_t albedo) -> std::uint8_t {
    const float w = srgb_to_linear(wanted), a = srgb_to_linear(albedo);
    if (w <= 0) return 0;
    if (a <= 0) return 255;
    return linear_to_srgb(std::min(1.0f, w / a));
  };
  return {channel(color.r, own.r), channel(color.g, own.g), channel(color.b, own.b), 255};
}

void projector_colors(std::span<const Rgba8> colors, std::span<const Rgba8> own, const ProjectorColorOptions& options,
                      std::span<Rgba8> out) {
  if (out.size() != colors.size())
    throw InvalidInput("projector colours: " + std::to_string(out.size()) + " outputs for " +
                       std::to_string(colors.size()) + " vertices");
  const Rgba8 white{255, 255, 255, 255};
  for (std::size_t i = 0; i < colors.size(); ++i) {
    if (i < own.size()) {
      out[i] = projector_color(colors[i], own[i], options);
    } else {
      // A vertex the scan did not have: painted, on an unknown (white) surface.
      ProjectorColorOptions whole = options;
      whole.content = ProjectorContent::whole_model;
      out[i] = projector_color(colors[i], white, whole);
    }
  }
}

}  // namespace scanpaint::projector
