// vpsim image I/O and comparison — the files a render leaves behind and the diff between two.
//
// OpenEXR output is the result of record: FLOAT channels R, G, B, A and Z (depth) plus every
// Image::metadata entry as a string attribute. PNG is an 8-bit RGBA preview. compare_images()
// reports MAE, RMSE, PSNR and max |Δ| over RGBA (depth separately); error_image() turns the
// per-pixel difference into a heat-ramp picture. Layout, formulas and colour mapping are in
// docs/images.md.
//
// Orientation: Image pixel (x, y) has y_i = 0 at the bottom; both file formats store the top
// row (y_i = height - 1) first. Every failure throws vpsim::Error naming the file.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

#include "sim/image.h"

namespace vpsim {

// ---- OpenEXR -------------------------------------------------------------------------------

// Writes a scanline EXR (ZIP compression) with FLOAT channels R, G, B, A, Z and one string
// attribute per metadata entry. Values are rounded to float. Throws "ImageIO" on failure, on
// an image whose buffers do not match its size, and on a metadata key that collides with a
// standard EXR attribute (e.g. "channels").
void write_exr(const Image& image, const std::filesystem::path& path);

// Reads an EXR written by write_exr (or any scanline/tiled EXR with R, G, B, A channels).
// Z is optional (depth defaults to 1.0, the far plane, when absent); every string attribute
// becomes a metadata entry. Throws "ImageIO" naming the file when it is missing, unreadable
// or lacks a required channel (Z too when `require_depth`).
Image read_exr(const std::filesystem::path& path, bool require_depth = false);

// ---- PNG preview ---------------------------------------------------------------------------

// Writes an 8-bit RGBA PNG: each channel clamped to [0, 1], ×255, rounded to nearest; colour
// is written as stored (no un-premultiply, no compositing over a background). Metadata is
// written as tEXt chunks. Throws "ImageIO" on failure.
void write_png(const Image& image, const std::filesystem::path& path);

// ---- Comparison ----------------------------------------------------------------------------

struct CompareResult {
  int width = 0;
  int height = 0;
  std::size_t pixels = 0;            // width × height
  std::size_t differing_pixels = 0;  // pixels with any RGBA |Δ| > pixel_threshold
  double pixel_threshold = 0;
  double mae = 0;      // mean |Δ| over the 4·pixels RGBA values
  double rmse = 0;     // sqrt(mean Δ²) over the same values
  double psnr = 0;     // 20·log10(1 / rmse) in dB (peak 1.0); +inf when rmse == 0
  double max_abs = 0;  // max |Δ| over RGBA
  int max_x = -1;      // first pixel / channel where max_abs occurs (-1 when max_abs == 0)
  int max_y = -1;
  int max_channel = -1;
  bool depth_compared = false;  // both images carry depth
  double max_abs_depth = 0;     // max |ΔZ| (0 unless depth_compared), not part of the above
  double channel_max_abs[4] = {0, 0, 0, 0};  // max |Δ| per R, G, B, A

  bool identical() const { return max_abs == 0 && max_abs_depth == 0; }
};

// Compares a and b value by value. |Δ| is 0 when both values are equal (including equal
// infinities) or both NaN, +inf when exactly one is NaN, |a − b| otherwise. Sizes must match
// (throws "ImageSizeMismatch" naming both sizes). Depth is compared only when both images
// carry it.
CompareResult compare_images(const Image& a, const Image& b, double pixel_threshold = 0);

// Heat-ramp visualisation of the difference: t = min(1, gain × max_c |Δ_c|) over RGBA,
// colour black (t = 0) → red (1/3) → yellow (2/3) → white (1), alpha 1; the depth channel
// holds |ΔZ| unscaled. Metadata records the gain and the compared sizes.
Image error_image(const Image& a, const Image& b, double gain = 1.0);

// Readable multi-line report (one "name  value" line per metric; PSNR prints "inf" when the
// images are identical).
std::string format_compare(const CompareResult& result);

}  // namespace vpsim
