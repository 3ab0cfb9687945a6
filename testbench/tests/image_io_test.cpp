// Tests for testbench/image_io: EXR round trip, PNG preview bytes and orientation, compare
// metrics against hand-derived values, error image mapping, and the named errors.
#include <png.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "sim/error.h"
#include "testbench/image_io/image_io.h"
#include "testbench/tests/test_support.h"

namespace vpsim {
namespace {

namespace fs = std::filesystem;

// A fresh scratch directory per test, removed afterwards.
class ImageIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(VPSIM_BINARY_DIR) / "image_io_test.scratch" / info->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path file(const std::string& name) const { return dir_ / name; }

 private:
  fs::path dir_;
};

// Float-representable values that differ per pixel and channel, including negatives,
// values above 1 and infinities in depth.
Image pattern_image(int w, int h) {
  Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 4; ++c)
        img.channel(x, y, c) = static_cast<double>(static_cast<float>(
            0.001f * static_cast<float>(x + 7 * y) + 0.25f * static_cast<float>(c) - 0.3f));
      img.depth[img.pixel(x, y)] =
          static_cast<double>(0.125f * static_cast<float>(x) + 1.0f / static_cast<float>(3 + y));
    }
  img.depth[img.pixel(w - 1, h - 1)] = std::numeric_limits<double>::infinity();
  img.metadata["vpsim.scene_hash"] = "9f86d081884c7d65";
  img.metadata["vpsim.mode"] = "golden";
  img.metadata["vpsim.samples"] = "123456789";
  img.metadata["vpsim.host_seconds"] = "0.4375";
  img.metadata["comment with spaces"] = "";
  return img;
}

// Reads an 8-bit RGBA PNG with libpng's simplified API; rows come top first.
std::vector<unsigned char> read_png_rgba(const fs::path& path, int* w, int* h) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  EXPECT_NE(png_image_begin_read_from_file(&image, path.string().c_str()), 0) << image.message;
  image.format = PNG_FORMAT_RGBA;
  std::vector<unsigned char> bytes(PNG_IMAGE_SIZE(image));
  EXPECT_NE(png_image_finish_read(&image, nullptr, bytes.data(), 0, nullptr), 0) << image.message;
  *w = static_cast<int>(image.width);
  *h = static_cast<int>(image.height);
  return bytes;
}

// Writes a minimal uncompressed scanline OpenEXR by hand (little-endian host), FLOAT
// channels given in alphabetical order, so the reader is checked against an independent
// writer. value(channel, x, file_row) gives the samples; file row 0 is the first stored.
template <typename F>
void write_raw_exr(const fs::path& path, int w, int h, const std::vector<std::string>& channels,
                   F value) {
  std::string out;
  auto bytes = [&](const void* p, std::size_t n) { out.append(static_cast<const char*>(p), n); };
  auto i32 = [&](std::int32_t v) { bytes(&v, 4); };
  auto f32 = [&](float v) { bytes(&v, 4); };
  auto attr = [&](const char* name, const char* type, std::int32_t size) {
    bytes(name, std::strlen(name) + 1);
    bytes(type, std::strlen(type) + 1);
    i32(size);
  };
  const std::uint8_t magic[8] = {0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0};
  bytes(magic, 8);
  std::int32_t chlist_size = 1;
  for (const auto& c : channels) chlist_size += static_cast<std::int32_t>(c.size()) + 1 + 16;
  attr("channels", "chlist", chlist_size);
  for (const auto& c : channels) {
    bytes(c.c_str(), c.size() + 1);
    i32(2);  // FLOAT
    const std::uint8_t linear_and_reserved[4] = {0, 0, 0, 0};
    bytes(linear_and_reserved, 4);
    i32(1);
    i32(1);
  }
  out.push_back('\0');
  attr("compression", "compression", 1);
  out.push_back('\0');  // NO_COMPRESSION
  for (const char* window : {"dataWindow", "displayWindow"}) {
    attr(window, "box2i", 16);
    i32(0);
    i32(0);
    i32(w - 1);
    i32(h - 1);
  }
  attr("lineOrder", "lineOrder", 1);
  out.push_back('\0');  // INCREASING_Y
  attr("pixelAspectRatio", "float", 4);
  f32(1);
  attr("screenWindowCenter", "v2f", 8);
  f32(0);
  f32(0);
  attr("screenWindowWidth", "float", 4);
  f32(1);
  out.push_back('\0');  // end of header

  const std::size_t line_bytes = 4u * static_cast<std::size_t>(w) * channels.size();
  std::uint64_t offset = out.size() + 8u * static_cast<std::size_t>(h);
  for (int row = 0; row < h; ++row, offset += 8 + line_bytes) bytes(&offset, 8);
  for (int row = 0; row < h; ++row) {
    i32(row);
    i32(static_cast<std::int32_t>(line_bytes));
    for (const auto& c : channels)
      for (int x = 0; x < w; ++x) f32(value(c, x, row));
  }
  std::ofstream(path, std::ios::binary) << out;
}

// Expects `body` to throw vpsim::Error with `code` and a message containing `needle`.
template <typename F>
void expect_error(F body, const std::string& code, const std::string& needle) {
  try {
    body();
    ADD_FAILURE() << "expected vpsim::Error " << code;
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), code) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

// ---- OpenEXR -----------------------------------------------------------------------------

TEST_F(ImageIoTest, ExrRoundTripIsExactIncludingDepthAndMetadata) {
  const Image img = pattern_image(13, 7);
  write_exr(img, file("a.exr"));
  const Image back = read_exr(file("a.exr"));
  ASSERT_EQ(back.width, 13);
  ASSERT_EQ(back.height, 7);
  EXPECT_EQ(back.rgba, img.rgba);
  EXPECT_EQ(back.depth, img.depth);
  EXPECT_EQ(back.metadata, img.metadata);
  EXPECT_TRUE(compare_images(img, back).identical());
}

TEST_F(ImageIoTest, ExrRoundsDoublesToFloat) {
  Image img(2, 1);
  img.channel(0, 0, 0) = 0.1;
  write_exr(img, file("f.exr"));
  EXPECT_EQ(read_exr(file("f.exr")).channel(0, 0, 0), static_cast<double>(0.1f));
}

TEST_F(ImageIoTest, ExrFileRowZeroIsTopRow) {
  // Hand-built file: R channel holds 10·file_row + x, so file row 0 must land at y_i = 1.
  const std::vector<std::string> channels = {"A", "B", "G", "R"};
  write_raw_exr(file("o.exr"), 3, 2, channels, [](const std::string& c, int x, int row) {
    return c == "R" ? static_cast<float>(10 * row + x) : 0.5f;
  });
  const Image img = read_exr(file("o.exr"));
  ASSERT_EQ(img.width, 3);
  ASSERT_EQ(img.height, 2);
  EXPECT_EQ(img.channel(0, 1, 0), 0);
  EXPECT_EQ(img.channel(2, 1, 0), 2);
  EXPECT_EQ(img.channel(0, 0, 0), 10);
  EXPECT_EQ(img.channel(2, 0, 0), 12);
  EXPECT_EQ(img.channel(1, 0, 3), 0.5);
  EXPECT_EQ(img.depth, std::vector<double>(6, 1.0));  // no Z channel: far plane
  // Together with the exact round trip this pins write_exr's row order too.
  write_exr(img, file("o2.exr"));
  EXPECT_EQ(read_exr(file("o2.exr")).rgba, img.rgba);
}

TEST_F(ImageIoTest, ExrWithoutDepthReadsFarPlane) {
  Image img(2, 2);
  img.depth.clear();
  write_exr(img, file("nz.exr"));
  const Image back = read_exr(file("nz.exr"));
  EXPECT_EQ(back.depth, std::vector<double>(4, 1.0));
}

TEST_F(ImageIoTest, ExrMissingFileIsNamedError) {
  expect_error([&] { read_exr(file("absent.exr")); }, "ImageIO", "absent.exr");
}

TEST_F(ImageIoTest, ExrUnreadableFileIsNamedError) {
  std::ofstream(file("junk.exr")) << "this is not an OpenEXR file";
  expect_error([&] { read_exr(file("junk.exr")); }, "ImageIO", "junk.exr");
}

TEST_F(ImageIoTest, ExrMissingChannelIsNamedError) {
  write_raw_exr(file("rgb.exr"), 2, 2, {"B", "G", "R"},
                [](const std::string&, int, int) { return 0.0f; });
  expect_error([&] { read_exr(file("rgb.exr")); }, "ImageIO", "'A'");
  expect_error([&] { read_exr(file("rgb.exr")); }, "ImageIO", "rgb.exr");
}

TEST_F(ImageIoTest, ExrUnwritablePathIsNamedError) {
  expect_error([&] { write_exr(Image(2, 2), file("no/such/dir/x.exr")); }, "ImageIO", "x.exr");
}

TEST_F(ImageIoTest, ExrMetadataKeyCollidingWithHeaderIsRefused) {
  Image img(1, 1);
  img.metadata["channels"] = "RGBA";
  expect_error([&] { write_exr(img, file("c.exr")); }, "ImageIO", "'channels'");
}

// ---- PNG ---------------------------------------------------------------------------------

TEST_F(ImageIoTest, PngHasSizeBytesAndTopRowFirst) {
  Image img(5, 3);
  img.channel(0, 0, 0) = 1.0;  // bottom-left: red, alpha 0
  img.channel(4, 2, 1) = 0.5;  // top-right: G 0.5 → 128 (127.5 rounds up)
  img.channel(4, 2, 3) = 1.0;
  img.channel(2, 1, 0) = -0.2;  // clamps to 0
  img.channel(2, 1, 1) = 7.0;   // clamps to 255
  img.channel(2, 1, 2) = 0.2;   // 51
  img.channel(2, 1, 3) = 0.25;  // 63.75 → 64 (colour not un-premultiplied)
  write_png(img, file("p.png"));

  int w = 0, h = 0;
  const auto px = read_png_rgba(file("p.png"), &w, &h);
  ASSERT_EQ(w, 5);
  ASSERT_EQ(h, 3);
  ASSERT_EQ(px.size(), 5u * 3u * 4u);
  auto at = [&](int x, int row, int c) { return static_cast<int>(px[(row * 5 + x) * 4 + c]); };
  // Image y_i = 0 is the last file row.
  EXPECT_EQ(at(0, 2, 0), 255);
  EXPECT_EQ(at(0, 2, 3), 0);
  EXPECT_EQ(at(0, 0, 0), 0);
  EXPECT_EQ(at(4, 0, 1), 128);
  EXPECT_EQ(at(4, 0, 3), 255);
  EXPECT_EQ(at(2, 1, 0), 0);
  EXPECT_EQ(at(2, 1, 1), 255);
  EXPECT_EQ(at(2, 1, 2), 51);
  EXPECT_EQ(at(2, 1, 3), 64);
}

TEST_F(ImageIoTest, PngCarriesMetadataAsText) {
  Image img(2, 2);
  img.metadata["vpsim.mode"] = "golden";
  write_png(img, file("m.png"));
  std::ifstream in(file("m.png"), std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(bytes.find(std::string("tEXtvpsim.mode\0golden", 21)), std::string::npos);
}

TEST_F(ImageIoTest, PngUnwritablePathIsNamedError) {
  expect_error([&] { write_png(Image(2, 2), file("no/such/dir/x.png")); }, "ImageIO", "x.png");
}

// ---- Comparison --------------------------------------------------------------------------

TEST(CompareImages, OnePixelOneChannelHandDerived) {
  Image a(4, 4), b(4, 4);
  b.channel(2, 1, 1) = 0.5;
  const CompareResult r = compare_images(a, b);
  EXPECT_EQ(r.pixels, 16u);
  EXPECT_DOUBLE_EQ(r.mae, 0.5 / 64);
  EXPECT_DOUBLE_EQ(r.rmse, std::sqrt(0.25 / 64));
  EXPECT_DOUBLE_EQ(r.psnr, 20 * std::log10(1 / std::sqrt(0.25 / 64)));
  EXPECT_NEAR(r.psnr, 24.0824, 1e-4);
  EXPECT_EQ(r.max_abs, 0.5);
  EXPECT_EQ(r.max_x, 2);
  EXPECT_EQ(r.max_y, 1);
  EXPECT_EQ(r.max_channel, 1);
  EXPECT_EQ(r.differing_pixels, 1u);
  EXPECT_EQ(r.max_abs_depth, 0);
  EXPECT_FALSE(r.identical());
}

TEST(CompareImages, ThresholdAndDepthAndSeveralPixels) {
  Image a(2, 2), b(2, 2);
  b.channel(0, 0, 0) = 0.1;   // |Δ| 0.1
  b.channel(1, 0, 3) = 0.3;   // |Δ| 0.3
  b.channel(1, 1, 2) = -0.2;  // |Δ| 0.2
  b.depth[b.pixel(0, 1)] = 0.75;
  CompareResult r = compare_images(a, b, 0.15);
  EXPECT_EQ(r.differing_pixels, 2u);
  EXPECT_DOUBLE_EQ(r.mae, 0.6 / 16);
  EXPECT_DOUBLE_EQ(r.rmse, std::sqrt((0.01 + 0.09 + 0.04) / 16));
  EXPECT_DOUBLE_EQ(r.max_abs, 0.3);
  EXPECT_DOUBLE_EQ(r.max_abs_depth, 0.25);
  EXPECT_DOUBLE_EQ(r.channel_max_abs[2], 0.2);
  EXPECT_TRUE(r.depth_compared);
  EXPECT_EQ(compare_images(a, b).differing_pixels, 3u);
}

TEST(CompareImages, IdenticalImagesHaveInfinitePsnr) {
  const Image a = pattern_image(3, 3);
  const CompareResult r = compare_images(a, a);
  EXPECT_TRUE(r.identical());
  EXPECT_TRUE(std::isinf(r.psnr));
  EXPECT_EQ(r.differing_pixels, 0u);
  const std::string report = format_compare(r);
  EXPECT_NE(report.find("PSNR              inf"), std::string::npos) << report;
}

TEST(CompareImages, NanAgainstNumberIsInfiniteError) {
  Image a(1, 1), b(1, 1);
  a.channel(0, 0, 0) = std::nan("");
  EXPECT_TRUE(std::isinf(compare_images(a, b).max_abs));
  b.channel(0, 0, 0) = std::nan("");
  EXPECT_EQ(compare_images(a, b).max_abs, 0);
}

TEST(CompareImages, SizeMismatchNamesBothSizes) {
  expect_error([] { compare_images(Image(4, 4), Image(3, 5)); }, "ImageSizeMismatch",
               "A is 4x4, B is 3x5");
  expect_error([] { error_image(Image(4, 4), Image(4, 2)); }, "ImageSizeMismatch", "4x2");
}

TEST(CompareImages, ReportListsEveryMetric) {
  Image a(4, 4), b(4, 4);
  b.channel(2, 1, 1) = 0.5;
  const std::string s = format_compare(compare_images(a, b));
  for (const char* needle :
       {"MAE               0.0078125", "RMSE              0.0625", "PSNR              24.08 dB",
        "0.5 at (2, 1) channel G", "differing pixels  1 (6.25%)", "max |d| depth     0"})
    EXPECT_NE(s.find(needle), std::string::npos) << needle << "\n" << s;
}

TEST(ErrorImage, HeatRampAndDepth) {
  Image a(4, 1), b(4, 1);
  b.channel(1, 0, 0) = 0.1;  // t = 1/6 with gain 5/3 → half red
  b.channel(2, 0, 3) = 0.3;  // t = 0.5 → red, half green
  b.channel(3, 0, 2) = 0.9;  // t = 1.5 → clamped: white
  b.depth[3] = 0.5;
  const Image e = error_image(a, b, 5.0 / 3.0);
  auto rgb = [&](int x) {
    return std::vector<double>{e.channel(x, 0, 0), e.channel(x, 0, 1), e.channel(x, 0, 2)};
  };
  EXPECT_EQ(rgb(0), (std::vector<double>{0, 0, 0}));
  EXPECT_NEAR(rgb(1)[0], 0.5, 1e-12);
  EXPECT_EQ(rgb(1)[1], 0);
  EXPECT_EQ(rgb(2)[0], 1);
  EXPECT_NEAR(rgb(2)[1], 0.5, 1e-12);
  EXPECT_EQ(rgb(2)[2], 0);
  EXPECT_EQ(rgb(3), (std::vector<double>{1, 1, 1}));
  for (int x = 0; x < 4; ++x) EXPECT_EQ(e.channel(x, 0, 3), 1.0);
  EXPECT_EQ(e.depth[3], 0.5);
  EXPECT_EQ(e.depth[0], 0);
}

}  // namespace
}  // namespace vpsim
