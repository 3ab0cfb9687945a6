// OpenEXR reader and writer for vpsim::Image (scanline, FLOAT R, G, B, A, Z + string metadata).
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>

#include <array>
#include <exception>
#include <vector>

#include "sim/error.h"
#include "testbench/image_io/image_check.h"
#include "testbench/image_io/image_io.h"

namespace vpsim {
namespace {

constexpr std::array<const char*, 4> kColourChannels = {"R", "G", "B", "A"};
constexpr const char* kDepthChannel = "Z";

// Planar float buffers in file order: row 0 is the top row (y_i = height - 1).
struct Planes {
  int width = 0;
  int height = 0;
  std::array<std::vector<float>, 5> plane;  // R, G, B, A, Z

  Planes(int w, int h) : width(w), height(h) {
    for (auto& p : plane) p.assign(static_cast<std::size_t>(w) * h, 0.0f);
  }
  std::size_t at(int x, int file_row) const {
    return static_cast<std::size_t>(file_row) * width + x;
  }
  Imf::Slice slice(int c) {
    return Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(plane[c].data()), sizeof(float),
                      sizeof(float) * static_cast<std::size_t>(width));
  }
};

}  // namespace

// ---- Writer ------------------------------------------------------------------------------

void write_exr(const Image& image, const std::filesystem::path& path) {
  const std::string name = path.string();
  image_io_detail::check_buffers(image, "ImageIO", name);
  if (image.width == 0 || image.height == 0)
    fail("ImageIO", "{}: cannot write an empty {}x{} image as OpenEXR", name, image.width,
         image.height);
  const bool has_depth = !image.depth.empty();

  Planes planes(image.width, image.height);
  for (int y = 0; y < image.height; ++y) {
    const int row = image.height - 1 - y;
    for (int x = 0; x < image.width; ++x) {
      const std::size_t dst = planes.at(x, row);
      for (int c = 0; c < 4; ++c) planes.plane[c][dst] = static_cast<float>(image.channel(x, y, c));
      if (has_depth) planes.plane[4][dst] = static_cast<float>(image.depth[image.pixel(x, y)]);
    }
  }

  try {
    Imf::Header header(image.width, image.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    header.lineOrder() = Imf::INCREASING_Y;
    for (const char* c : kColourChannels) header.channels().insert(c, Imf::Channel(Imf::FLOAT));
    if (has_depth) header.channels().insert(kDepthChannel, Imf::Channel(Imf::FLOAT));
    for (const auto& [key, value] : image.metadata) {
      if (key.empty()) fail("ImageIO", "{}: metadata key is empty", name);
      if (header.find(key) != header.end())
        fail("ImageIO", "{}: metadata key '{}' collides with a standard OpenEXR attribute", name,
             key);
      header.insert(key, Imf::StringAttribute(value));
    }

    Imf::FrameBuffer frame;
    for (int c = 0; c < 4; ++c) frame.insert(kColourChannels[c], planes.slice(c));
    if (has_depth) frame.insert(kDepthChannel, planes.slice(4));

    Imf::OutputFile file(name.c_str(), header);
    file.setFrameBuffer(frame);
    file.writePixels(image.height);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    fail("ImageIO", "cannot write OpenEXR file {}: {}", name, e.what());
  }
}

// ---- Reader ------------------------------------------------------------------------------

Image read_exr(const std::filesystem::path& path, bool require_depth) {
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    fail("ImageIO", "cannot read OpenEXR file {}: no such file", name);

  try {
    Imf::InputFile file(name.c_str());
    const Imf::Header& header = file.header();
    const Imath::Box2i window = header.dataWindow();
    const int width = window.max.x - window.min.x + 1;
    const int height = window.max.y - window.min.y + 1;
    if (width <= 0 || height <= 0)
      fail("ImageIO", "{}: empty data window {}x{}", name, width, height);

    for (const char* c : kColourChannels)
      if (header.channels().findChannel(c) == nullptr)
        fail("ImageIO", "{}: required channel '{}' is missing", name, c);
    const bool has_depth = header.channels().findChannel(kDepthChannel) != nullptr;
    if (require_depth && !has_depth)
      fail("ImageIO", "{}: required channel '{}' (depth) is missing", name, kDepthChannel);

    // Buffers indexed from the data window's origin (which need not be (0, 0)).
    Planes planes(width, height);
    Imf::FrameBuffer frame;
    auto add = [&](const char* channel, int c) {
      frame.insert(channel,
                   Imf::Slice::Make(Imf::FLOAT, planes.plane[c].data(), window, sizeof(float),
                                    sizeof(float) * static_cast<std::size_t>(width)));
    };
    for (int c = 0; c < 4; ++c) add(kColourChannels[c], c);
    if (has_depth) add(kDepthChannel, 4);
    file.setFrameBuffer(frame);
    file.readPixels(window.min.y, window.max.y);

    Image image(width, height);
    for (int y = 0; y < height; ++y) {
      const int row = height - 1 - y;
      for (int x = 0; x < width; ++x) {
        const std::size_t src = planes.at(x, row);
        for (int c = 0; c < 4; ++c) image.channel(x, y, c) = planes.plane[c][src];
        if (has_depth) image.depth[image.pixel(x, y)] = planes.plane[4][src];
      }
    }
    for (auto it = header.begin(); it != header.end(); ++it)
      if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute()))
        image.metadata[it.name()] = s->value();
    return image;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    fail("ImageIO", "cannot read OpenEXR file {}: {}", name, e.what());
  }
}

}  // namespace vpsim
