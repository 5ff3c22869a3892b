// Colours for segment labels, shared by every writer that colours parts (PLY, OBJ/MTL, glTF,
// PNG), so the same label has the same colour everywhere.
//
// Labels 0..19 take a hand-picked palette of clearly distinguishable colours (saturated
// hues first, then darker and lighter variants; no near-white or near-black, so parts stay
// visible on both backgrounds). Label 20 and above walk the hue circle by the golden ratio
// (deterministic, every hue new), alternating three saturation/value levels. Negative labels
// (no segment) are mid grey.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

namespace cefm::io {

// How many labels take the hand-picked colours below (0..19).
inline constexpr int32_t kFixedPartColors = 20;

inline std::array<uint8_t, 3> part_color(int32_t label) {
  static constexpr std::array<std::array<uint8_t, 3>, 20> kFixed = {{
      {230, 25, 75},    // red
      {60, 180, 75},    // green
      {0, 130, 200},    // blue
      {255, 225, 25},   // yellow
      {245, 130, 48},   // orange
      {145, 30, 180},   // purple
      {70, 240, 240},   // cyan
      {240, 50, 230},   // magenta
      {210, 245, 60},   // lime
      {250, 190, 212},  // pink
      {0, 128, 128},    // teal
      {220, 190, 255},  // lavender
      {170, 110, 40},   // brown
      {255, 250, 200},  // beige
      {128, 0, 0},      // maroon
      {170, 255, 195},  // mint
      {128, 128, 0},    // olive
      {0, 90, 40},      // forest green
      {0, 0, 128},      // navy
      {100, 100, 100},  // dark grey
  }};
  static_assert(kFixed.size() == static_cast<size_t>(kFixedPartColors));
  if (label < 0) return {128, 128, 128};
  if (label < static_cast<int32_t>(kFixed.size())) return kFixed[static_cast<size_t>(label)];
  // Golden-ratio hue walk, HSV -> RGB.
  const int64_t k = static_cast<int64_t>(label) - static_cast<int64_t>(kFixed.size());
  const double golden = 0.6180339887498949;
  const double h = std::fmod(0.11 + static_cast<double>(k) * golden, 1.0) * 6.0;
  static constexpr double kSat[3] = {0.85, 0.55, 0.95};
  static constexpr double kVal[3] = {0.95, 0.80, 0.60};
  const double s = kSat[k % 3];
  const double v = kVal[k % 3];
  const int sector = static_cast<int>(h) % 6;
  const double f = h - std::floor(h);
  const double p = v * (1.0 - s);
  const double q = v * (1.0 - s * f);
  const double t = v * (1.0 - s * (1.0 - f));
  // Which of v, q, p, t each channel takes in the six hue sectors.
  const double level[4] = {v, q, p, t};
  static constexpr int kSector[6][3] = {{0, 3, 2}, {1, 0, 2}, {2, 0, 3},
                                        {2, 1, 0}, {3, 2, 0}, {0, 2, 1}};
  const double r = level[kSector[sector][0]];
  const double g = level[kSector[sector][1]];
  const double b = level[kSector[sector][2]];
  auto byte = [](double x) { return static_cast<uint8_t>(std::lround(x * 255.0)); };
  return {byte(r), byte(g), byte(b)};
}

}  // namespace cefm::io
