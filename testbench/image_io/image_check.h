// Internal to image_io: the consistency check every writer and the comparison run first.
#pragma once

#include <string>

#include "sim/error.h"
#include "sim/image.h"

namespace vpsim::image_io_detail {

// Throws `code` when the image's buffers do not match its width and height. `what` names the
// image (a file path or "A"/"B") in the message. Depth may be empty (no depth channel).
inline void check_buffers(const Image& image, const std::string& code, const std::string& what) {
  if (image.width < 0 || image.height < 0)
    fail(code, "{}: negative image size {}x{}", what, image.width, image.height);
  const std::size_t n = static_cast<std::size_t>(image.width) * image.height;
  if (image.rgba.size() != 4 * n)
    fail(code, "{}: {}x{} image has {} RGBA values, expected {}", what, image.width, image.height,
         image.rgba.size(), 4 * n);
  if (!image.depth.empty() && image.depth.size() != n)
    fail(code, "{}: {}x{} image has {} depth values, expected {} (or none)", what, image.width,
         image.height, image.depth.size(), n);
}

}  // namespace vpsim::image_io_detail
