// 8-bit RGBA PNG preview writer (libpng), with the image metadata as tEXt chunks.
#include <png.h>

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <vector>

#include "sim/error.h"
#include "testbench/image_io/image_check.h"
#include "testbench/image_io/image_io.h"

namespace vpsim {
namespace {

// libpng reports errors through a callback that must not return; it records the message and
// longjmps back into write_rows(). Only plain C data lives in write_rows()'s frame.
struct PngErrorState {
  char message[256] = "";
};

void on_png_error(png_structp png, png_const_charp message) {
  auto* state = static_cast<PngErrorState*>(png_get_error_ptr(png));
  std::snprintf(state->message, sizeof state->message, "%s", message);
  png_longjmp(png, 1);
}

void on_png_warning(png_structp, png_const_charp) {}

// Writes the rows (top row first) to an open file; returns false with state->message set.
bool write_rows(std::FILE* out, png_uint_32 width, png_uint_32 height, png_bytep* rows,
                png_textp text, int text_count, PngErrorState* state) {
  png_structp png =
      png_create_write_struct(PNG_LIBPNG_VER_STRING, state, on_png_error, on_png_warning);
  if (png == nullptr) {
    std::snprintf(state->message, sizeof state->message, "out of memory");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    if (info == nullptr) std::snprintf(state->message, sizeof state->message, "out of memory");
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, out);
  png_set_IHDR(png, info, width, height, 8, PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (text_count > 0) png_set_text(png, info, text, text_count);
  png_set_rows(png, info, rows);
  png_write_png(png, info, PNG_TRANSFORM_IDENTITY, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

// [0, 1] clamp, ×255, round to nearest; NaN writes 0.
png_byte to_byte(double v) {
  if (!(v > 0)) return 0;
  if (v >= 1) return 255;
  return static_cast<png_byte>(std::lround(v * 255.0));
}

}  // namespace

void write_png(const Image& image, const std::filesystem::path& path) {
  const std::string name = path.string();
  image_io_detail::check_buffers(image, "ImageIO", name);
  if (image.width == 0 || image.height == 0)
    fail("ImageIO", "{}: cannot write an empty {}x{} image as PNG", name, image.width,
         image.height);

  // Pixels in file order: row 0 is y_i = height - 1.
  const std::size_t stride = 4u * static_cast<std::size_t>(image.width);
  std::vector<png_byte> bytes(stride * image.height);
  std::vector<png_bytep> rows(image.height);
  for (int row = 0; row < image.height; ++row) {
    const int y = image.height - 1 - row;
    png_bytep dst = bytes.data() + stride * row;
    rows[row] = dst;
    for (int x = 0; x < image.width; ++x)
      for (int c = 0; c < 4; ++c) dst[4 * x + c] = to_byte(image.channel(x, y, c));
  }

  // tEXt keywords are 1–79 Latin-1 characters; longer keys are truncated by libpng's rules,
  // so keep only the ones that fit.
  std::vector<png_text> text;
  for (const auto& [key, value] : image.metadata) {
    if (key.empty() || key.size() > 79) continue;
    png_text t{};
    t.compression = PNG_TEXT_COMPRESSION_NONE;
    t.key = const_cast<png_charp>(key.c_str());
    t.text = const_cast<png_charp>(value.c_str());
    t.text_length = value.size();
    text.push_back(t);
  }

  std::FILE* out = std::fopen(name.c_str(), "wb");
  if (out == nullptr) fail("ImageIO", "cannot open PNG file {} for writing", name);
  PngErrorState state;
  const bool ok =
      write_rows(out, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height),
                 rows.data(), text.data(), static_cast<int>(text.size()), &state);
  const bool closed = std::fclose(out) == 0;
  if (!ok) fail("ImageIO", "cannot write PNG file {}: {}", name, state.message);
  if (!closed) fail("ImageIO", "cannot write PNG file {}: close failed", name);
}

}  // namespace vpsim
