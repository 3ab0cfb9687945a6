// DICOM series reader (a directory of slice files, or one file) through GDCM: sorts slices by
// ImagePositionPatient projected on the slice normal, applies RescaleSlope/Intercept, puts
// gantry tilt (stacking direction not along the normal) into the Correction matrix as a shear,
// and reports irregular slice spacing. GDCM reads and decodes every file (uncompressed, RLE,
// JPEG, JPEG-LS, JPEG 2000) in a forked child process, so that an abort or crash inside GDCM
// on a malformed file becomes a MalformedFile error instead of taking the process down.
#include <fcntl.h>
#include <gdcmAttribute.h>
#include <gdcmImageReader.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <type_traits>

#include "sim/error.h"
#include "testbench/volume_io/io_detail.h"

namespace vpsim {

namespace fs = std::filesystem;
using namespace io;

namespace {

struct Slice {
  fs::path file;
  dvec3 position{0.0};
  double key = 0.0;  // position projected on the normal
  double slope = 1.0, inter = 0.0;
  std::vector<char> pixels;
};

// What GDCM reports about one slice. Trivially copyable: it crosses the pipe from the decoding
// child process as raw bytes.
struct GdcmSlice {
  unsigned dims[3] = {0, 0, 0};
  unsigned ndim = 0;
  uint64_t buffer_length = 0;
  uint16_t spp = 1, bits_allocated = 8, bits_stored = 8, high_bit = 7, pixel_rep = 0;
  double dc[6] = {0, 0, 0, 0, 0, 0}, sp[3] = {0, 0, 0}, o[3] = {0, 0, 0};
  double slope = 1.0, inter = 0.0;
  char uid[72] = {};  // SeriesInstanceUID (a UI value holds at most 64 characters)
  bool have_tilt = false;
  double tilt = 0.0;

  gdcm::PixelFormat format() const {
    return gdcm::PixelFormat(spp, bits_allocated, bits_stored, high_bit, pixel_rep);
  }
};
static_assert(std::is_trivially_copyable_v<GdcmSlice>);

enum class GdcmResult { ok, read_failed, decode_failed };

// Reads one file's bytes with GDCM into `m`; decodes the pixels into `pixels` only when GDCM's
// image matches what the structural walk validated (Rows x Columns, pixel_bytes), so that a
// mismatch is reported by the caller's checks instead. Never throws.
GdcmResult gdcm_read(const std::vector<uint8_t>& bytes, const DicomStreamInfo& info, GdcmSlice& m,
                     std::vector<char>& pixels, std::string& why) {
  try {
    std::istringstream stream(std::string(bytes.begin(), bytes.end()));
    gdcm::ImageReader reader;
    reader.SetStream(stream);
    if (!reader.Read()) {
      why = "GDCM cannot read the file";
      return GdcmResult::read_failed;
    }
    const gdcm::Image& img = reader.GetImage();
    const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
    const unsigned* d = img.GetDimensions();
    m.ndim = img.GetNumberOfDimensions();
    for (int k = 0; k < 3; ++k) m.dims[k] = k < int(m.ndim) ? d[k] : 1;
    m.buffer_length = img.GetBufferLength();
    const gdcm::PixelFormat p = img.GetPixelFormat();
    m.spp = p.GetSamplesPerPixel();
    m.bits_allocated = p.GetBitsAllocated();
    m.bits_stored = p.GetBitsStored();
    m.high_bit = p.GetHighBit();
    m.pixel_rep = p.GetPixelRepresentation();
    std::memcpy(m.dc, img.GetDirectionCosines(), sizeof m.dc);
    std::memcpy(m.sp, img.GetSpacing(), sizeof m.sp);
    std::memcpy(m.o, img.GetOrigin(), sizeof m.o);
    m.slope = img.GetSlope();
    m.inter = img.GetIntercept();
    if (ds.FindDataElement(gdcm::Tag(0x0020, 0x000e))) {
      gdcm::Attribute<0x0020, 0x000e> a;
      a.SetFromDataSet(ds);
      const std::string uid = trim(std::string(a.GetValue()));
      std::memcpy(m.uid, uid.data(), std::min(uid.size(), sizeof m.uid - 1));
    }
    if (ds.FindDataElement(gdcm::Tag(0x0018, 0x1120))) {
      gdcm::Attribute<0x0018, 0x1120> a;
      a.SetFromDataSet(ds);
      m.tilt = a.GetValue();
      m.have_tilt = true;
    }
    if (m.dims[0] != info.columns || m.dims[1] != info.rows || m.dims[2] != 1 ||
        m.buffer_length != info.pixel_bytes || m.spp != 1)
      return GdcmResult::ok;  // not decoded: the caller reports the mismatch
    pixels.resize(info.pixel_bytes);
    if (!img.GetBuffer(pixels.data())) {
      pixels.clear();
      why = "GDCM reported a decoding failure";
      return GdcmResult::decode_failed;
    }
    return GdcmResult::ok;
  } catch (const std::exception& e) {
    why = fmt::format("exception: {}", e.what());
  } catch (...) {
    why = "unknown exception";
  }
  pixels.clear();
  return GdcmResult::read_failed;
}

// ---- decoding in a child process

// How long the child may take to parse and decode one slice before it is killed.
constexpr int kDecodeTimeoutSeconds = 10;

// Writes all of [p, p + n) to fd; false on error (the parent went away).
bool write_all(int fd, const void* p, std::size_t n) {
  const char* c = static_cast<const char*>(p);
  while (n > 0) {
    const ssize_t k = ::write(fd, c, n);
    if (k < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    c += k;
    n -= std::size_t(k);
  }
  return true;
}

// The child: reads and decodes with GDCM, replies through fd, and leaves with _exit (no atexit
// handlers, no stdio flush, no destructors of the parent's objects). Reply: 'R' + text (GDCM
// could not read the file), or 'M' + GdcmSlice followed by 'P' + the pixel bytes, 'E' + text
// (decoding failed) or 'N' (not decoded, the metadata does not match). A text is a uint32
// length and that many bytes.
[[noreturn]] void decode_child(int fd, const std::vector<uint8_t>& bytes,
                               const DicomStreamInfo& info) {
  const struct rlimit no_core = {0, 0};
  setrlimit(RLIMIT_CORE, &no_core);  // an abort in a codec leaves no core file behind
  for (int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGPIPE})
    signal(sig, SIG_DFL);  // a crash ends the child, whatever handlers the parent installed
  bool ok = true;
  try {
    GdcmSlice m;
    std::vector<char> px;
    std::string why;
    const GdcmResult r = gdcm_read(bytes, info, m, px, why);
    auto text = [&](char tag) {
      const uint32_t n = uint32_t(std::min<std::size_t>(why.size(), 4096));
      return write_all(fd, &tag, 1) && write_all(fd, &n, 4) && write_all(fd, why.data(), n);
    };
    if (r == GdcmResult::read_failed) {
      ok = text('R');
    } else {
      const char tag = 'M';
      ok = write_all(fd, &tag, 1) && write_all(fd, &m, sizeof m);
      if (ok && r == GdcmResult::decode_failed) {
        ok = text('E');
      } else if (ok && px.empty()) {
        const char n = 'N';
        ok = write_all(fd, &n, 1);
      } else if (ok) {
        const char p = 'P';
        ok = write_all(fd, &p, 1) && write_all(fd, px.data(), px.size());
      }
    }
  } catch (...) {
    ok = false;
  }
  _exit(ok ? 0 : 3);
}

// The parent's side: the child's pid and the read end of its pipe, a deadline, and the reason
// the child failed. The destructor kills and reaps a child still running (an error thrown
// while it runs).
class DecodeChild {
 public:
  DecodeChild(const std::vector<uint8_t>& bytes, const DicomStreamInfo& info,
              const std::string& file) {
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0)
      fail("ReadError", "{}: cannot create a pipe for the decoder ({})", file,
           std::strerror(errno));
    std::fflush(nullptr);  // buffered output is not written twice by the child
    const pid_t pid = fork();
    if (pid < 0) {
      const int err = errno;
      ::close(fds[0]);
      ::close(fds[1]);
      fail("ReadError", "{}: cannot fork the decoder ({})", file, std::strerror(err));
    }
    if (pid == 0) {
      ::close(fds[0]);
      decode_child(fds[1], bytes, info);
    }
    ::close(fds[1]);
    pid_ = pid;
    fd_ = fds[0];
    deadline_ = std::chrono::steady_clock::now() + std::chrono::seconds(kDecodeTimeoutSeconds);
  }
  DecodeChild(const DecodeChild&) = delete;
  DecodeChild& operator=(const DecodeChild&) = delete;
  ~DecodeChild() {
    if (fd_ >= 0) ::close(fd_);
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      while (::waitpid(pid_, nullptr, 0) < 0 && errno == EINTR) {
      }
    }
  }

  // Reads up to n bytes before end of file or the deadline; returns how many arrived.
  std::size_t read(void* dst, std::size_t n) {
    std::size_t got = 0;
    while (got < n && !eof_ && !timed_out_) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline_ - std::chrono::steady_clock::now());
      if (left.count() <= 0) {
        timed_out_ = true;
        break;
      }
      pollfd p{fd_, POLLIN, 0};
      const int r = ::poll(&p, 1, int(left.count()));
      if (r < 0 && errno == EINTR) continue;
      if (r == 0) {
        timed_out_ = true;
        break;
      }
      const ssize_t k = r < 0 ? -1 : ::read(fd_, static_cast<char*>(dst) + got, n - got);
      if (k < 0 && (errno == EINTR || errno == EAGAIN)) continue;
      if (k <= 0) {
        eof_ = true;
        break;
      }
      got += std::size_t(k);
    }
    return got;
  }

  std::string text() {
    uint32_t n = 0;
    if (read(&n, 4) != 4) return {};
    std::string s(std::min<uint32_t>(n, 4096), '\0');
    s.resize(read(s.data(), s.size()));
    return s;
  }

  // Ends the child (killed when the deadline has passed) and returns why it failed: "" when it
  // exited with status 0.
  std::string finish() {
    if (pid_ <= 0) return reason_;
    reason_ = wait_child();
    return reason_;
  }

 private:
  std::string wait_child() {
    ::close(fd_);
    fd_ = -1;
    int status = 0;
    while (true) {
      if (timed_out_) ::kill(pid_, SIGKILL);  // then wait for it without a limit
      const pid_t r = ::waitpid(pid_, &status, timed_out_ ? 0 : WNOHANG);
      if (r == pid_) break;
      if (r < 0 && errno != EINTR) {
        pid_ = -1;
        return fmt::format("lost the decoding process ({})", std::strerror(errno));
      }
      if (r == 0) {
        if (std::chrono::steady_clock::now() >= deadline_)
          timed_out_ = true;
        else
          ::usleep(1000);
      }
    }
    pid_ = -1;
    if (timed_out_) return fmt::format("timed out after {} s", kDecodeTimeoutSeconds);
    if (WIFSIGNALED(status)) return fmt::format("aborted by signal {}", WTERMSIG(status));
    if (WIFEXITED(status) && WEXITSTATUS(status) != 0)
      return fmt::format("exited with status {}", WEXITSTATUS(status));
    return {};
  }

  pid_t pid_ = -1;
  int fd_ = -1;
  std::string reason_;
  std::chrono::steady_clock::time_point deadline_;
  bool eof_ = false, timed_out_ = false;
};

// GDCM reads (and decodes) a file in a child process; its metadata into `m`, and the
// pixels (exactly info.pixel_bytes) into `pixels` unless the metadata does not match (the
// caller's checks then report it). Any failure of the child is MalformedFile naming the syntax.
void gdcm_read_isolated(const std::vector<uint8_t>& bytes, const DicomStreamInfo& info,
                        const std::string& file, GdcmSlice& m, std::vector<char>& pixels) {
  DecodeChild child(bytes, info, file);
  auto failed = [&](std::string reason) {
    const std::string end = child.finish();
    if (!end.empty()) reason = end;  // the child's death is the cause of a short reply
    fail("MalformedFile", "{}: GDCM could not decode the {} pixel data ({})", file,
         info.compressed ? info.compressed : "uncompressed",
         reason);
  };
  char tag = 0;
  if (child.read(&tag, 1) != 1) failed("no reply");
  if (tag == 'R') failed(child.text());
  if (tag != 'M' || child.read(&m, sizeof m) != sizeof m) failed("a malformed reply");
  if (child.read(&tag, 1) != 1) failed("no reply after the metadata");
  if (tag == 'E') failed(child.text());
  if (tag == 'P') {
    pixels.resize(info.pixel_bytes);
    const std::size_t got = child.read(pixels.data(), pixels.size());
    if (got != pixels.size()) failed(fmt::format("returned {} of {} bytes", got, pixels.size()));
    char extra;
    if (child.read(&extra, 1) != 0)
      failed(fmt::format("returned more than {} bytes", pixels.size()));
  } else if (tag != 'N') {
    failed("a malformed reply");
  }
  const std::string end = child.finish();
  if (!end.empty()) failed(end);
}

bool has_dicm_magic(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  char buf[132];
  if (!in.read(buf, 132)) return false;
  return std::memcmp(buf + 128, "DICM", 4) == 0;
}

std::vector<fs::path> series_files(const fs::path& dir) {
  std::vector<fs::path> dcm, other;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file()) continue;
    const std::string ext = lower(e.path().extension().string());
    if (ext == ".dcm")
      dcm.push_back(e.path());
    else if (e.path().filename().string()[0] != '.' && has_dicm_magic(e.path()))
      other.push_back(e.path());
  }
  if (ec) fail("ReadError", "{}: cannot list the directory ({})", dir.string(), ec.message());
  std::vector<fs::path> out = dcm.empty() ? other : dcm;
  std::sort(out.begin(), out.end());
  return out;
}

// What a skipped non-image object is, for the note.
std::string non_image_kind(const DicomStreamInfo& info) {
  static const std::pair<const char*, const char*> names[] = {
      {"1.2.840.10008.5.1.4.1.1.88.11", "Basic Text SR"},
      {"1.2.840.10008.5.1.4.1.1.88.22", "Enhanced SR"},
      {"1.2.840.10008.5.1.4.1.1.88.33", "Comprehensive SR"},
      {"1.2.840.10008.5.1.4.1.1.88.59", "Key Object Selection"},
      {"1.2.840.10008.5.1.4.1.1.88.67", "X-Ray Radiation Dose SR"},
      {"1.2.840.10008.5.1.4.1.1.11.1", "Grayscale Softcopy Presentation State"},
      {"1.2.840.10008.5.1.4.1.1.104.1", "Encapsulated PDF"},
      {"1.2.840.10008.5.1.4.1.1.481.3", "RT Structure Set"},
      {"1.2.840.10008.5.1.4.1.1.66", "Raw Data"},
  };
  if (info.sop_class == kDicomDirSopClass) return "DICOMDIR";
  std::string name = info.sop_class.empty() ? std::string("no SOP class")
                                            : "SOP class " + printable(info.sop_class, 64);
  for (const auto& [uid, n] : names)
    if (info.sop_class == uid) name = n;
  return info.have_pixels ? name : "no PixelData: " + name;
}

}  // namespace

Volume load_dicom_series(const fs::path& dir_or_file, const LoadOptions& options) {
  const std::string source = dir_or_file.string();
  std::error_code ec;
  if (!fs::exists(dir_or_file, ec)) fail("FileNotFound", "{}: no such file or directory", source);
  const bool is_dir = fs::is_directory(dir_or_file, ec);
  const std::vector<fs::path> files =
      is_dir ? series_files(dir_or_file) : std::vector<fs::path>{dir_or_file};
  if (files.empty())
    fail("UnsupportedFormat", "{}: directory holds no DICOM files (*.dcm)", source);

  std::vector<Slice> slices;
  slices.reserve(files.size());
  std::array<unsigned, 2> dims{0, 0};
  dvec3 row(0.0), col(0.0);
  double sx = 1, sy = 1, sz = 1;
  gdcm::PixelFormat pf;
  std::string series_uid;
  double tilt_tag = 0.0;
  bool have_tilt_tag = false;
  bool no_preamble = false;
  // Non-image objects skipped in a directory: kind -> file names.
  std::vector<std::pair<std::string, std::vector<std::string>>> skipped;
  std::size_t skipped_count = 0;
  for (const auto& f : files) {
    // GDCM trusts lengths and tags it should not (it aborts or overreads on some malformed
    // files): the stream is checked first, and GDCM reads the checked bytes in a child process
    // (a codec may still abort on a bad fragment, and GDCM's image helpers assert on a tag of
    // an unexpected VR, e.g. PixelSpacing that is not DS: found by fuzz_dicom).
    const std::vector<uint8_t> bytes = read_file(f);
    const DicomStreamInfo info = check_dicom_stream(bytes, f.string(), /*allow_non_image=*/is_dir);
    if (info.non_image) {
      const std::string kind = non_image_kind(info);
      auto it = std::find_if(skipped.begin(), skipped.end(),
                             [&](const auto& k) { return k.first == kind; });
      if (it == skipped.end()) it = skipped.insert(skipped.end(), {kind, {}});
      it->second.push_back(f.filename().string());
      ++skipped_count;
      continue;
    }
    if (info.no_preamble) no_preamble = true;
    GdcmSlice m;
    Slice s;
    gdcm_read_isolated(bytes, info, f.string(), m, s.pixels);
    const unsigned* d = m.dims;
    if (d[0] != info.columns || d[1] != info.rows)
      fail("MalformedFile", "{}: GDCM sees {}x{} pixels, the Rows/Columns tags say {}x{}",
           f.string(), d[0], d[1], info.columns, info.rows);
    if (m.buffer_length != info.pixel_bytes)
      fail("MalformedFile", "{}: GDCM would decode {} pixel bytes, PixelData holds {}", f.string(),
           m.buffer_length, info.pixel_bytes);
    if (m.ndim == 3 && d[2] > 1)
      fail("UnsupportedFormat", "{}: multi-frame image ({} frames) not supported", f.string(),
           d[2]);
    const gdcm::PixelFormat p = m.format();
    if (p.GetSamplesPerPixel() != 1)
      fail("UnsupportedFormat", "{}: {} samples per pixel (only greyscale is supported)",
           f.string(), p.GetSamplesPerPixel());
    if (s.pixels.size() != info.pixel_bytes)
      fail("MalformedFile", "{}: GDCM did not decode the pixel data", f.string());
    const double* dc = m.dc;
    const dvec3 r(dc[0], dc[1], dc[2]), c(dc[3], dc[4], dc[5]);
    const double* sp = m.sp;
    const double* o = m.o;
    for (int k = 0; k < 6; ++k)
      if (!std::isfinite(dc[k]))
        fail("MalformedFile", "{}: ImageOrientationPatient has the non-finite entry {}", f.string(),
             dc[k]);
    const double nlen = glm::length(glm::cross(r, c));
    if (!(nlen > 1e-6) || !std::isfinite(nlen))
      fail("MalformedFile", "{}: ImageOrientationPatient row and column are parallel or zero",
           f.string());
    for (int k = 0; k < 2; ++k)
      if (!(sp[k] > 0) || !std::isfinite(sp[k]))
        fail("MalformedFile", "{}: PixelSpacing {} is {} (must be positive and finite)", f.string(),
             k, sp[k]);
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(o[k]))
        fail("MalformedFile", "{}: ImagePositionPatient has the non-finite entry {}", f.string(),
             o[k]);
    if (!std::isfinite(m.slope) || !std::isfinite(m.inter))
      fail("MalformedFile", "{}: RescaleSlope {} / RescaleIntercept {} are not finite", f.string(),
           m.slope, m.inter);
    const std::string uid(m.uid);
    if (slices.empty()) {
      dims = {d[0], d[1]};
      row = r;
      col = c;
      sx = sp[0];
      sy = sp[1];
      sz = sp[2];
      pf = p;
      series_uid = uid;
      tilt_tag = m.tilt;
      have_tilt_tag = m.have_tilt;
    } else {
      if (d[0] != dims[0] || d[1] != dims[1])
        fail("InconsistentSeries", "{}: {}x{} pixels, the series has {}x{}", f.string(), d[0], d[1],
             dims[0], dims[1]);
      if (glm::length(r - row) > 1e-4 || glm::length(c - col) > 1e-4)
        fail("InconsistentSeries", "{}: ImageOrientationPatient differs from the series",
             f.string());
      if (std::abs(sp[0] - sx) > 1e-6 || std::abs(sp[1] - sy) > 1e-6)
        fail("InconsistentSeries", "{}: PixelSpacing differs from the series", f.string());
      if (p.GetScalarType() != pf.GetScalarType())
        fail("InconsistentSeries", "{}: pixel type {} differs from the series ({})", f.string(),
             p.GetScalarTypeAsString(), pf.GetScalarTypeAsString());
      if (uid != series_uid)
        fail("MultipleSeries",
             "{}: SeriesInstanceUID '{}' differs from '{}' (one series per "
             "directory)",
             f.string(), uid, series_uid);
    }
    s.file = f;
    s.position = dvec3(o[0], o[1], o[2]);
    s.slope = m.slope;
    s.inter = m.inter;
    slices.push_back(std::move(s));
  }

  std::string skipped_text;
  for (const auto& [kind, names] : skipped) {
    std::string list;
    for (std::size_t k = 0; k < names.size() && k < 5; ++k)
      list += (k ? ", " : "") + printable(names[k], 40);
    if (names.size() > 5) list += fmt::format(", ... ({} more)", names.size() - 5);
    skipped_text +=
        fmt::format("{}{} x {} ({})", skipped_text.empty() ? "" : "; ", names.size(), kind, list);
  }
  if (slices.empty())
    fail("UnsupportedFormat",
         "{}: directory holds no DICOM image ({} non-image object{} skipped: {})", source,
         skipped_count, skipped_count == 1 ? "" : "s", skipped_text);

  Scalar type;
  switch (pf.GetScalarType()) {
    case gdcm::PixelFormat::UINT8:
      type = Scalar::u8;
      break;
    case gdcm::PixelFormat::INT8:
      type = Scalar::i8;
      break;
    case gdcm::PixelFormat::UINT12:
    case gdcm::PixelFormat::UINT16:
      type = Scalar::u16;
      break;
    case gdcm::PixelFormat::INT12:
    case gdcm::PixelFormat::INT16:
      type = Scalar::i16;
      break;
    case gdcm::PixelFormat::UINT32:
      type = Scalar::u32;
      break;
    case gdcm::PixelFormat::INT32:
      type = Scalar::i32;
      break;
    case gdcm::PixelFormat::FLOAT32:
      type = Scalar::f32;
      break;
    case gdcm::PixelFormat::FLOAT64:
      type = Scalar::f64;
      break;
    default:
      fail("UnsupportedType", "{}: DICOM pixel type {} not supported", source,
           pf.GetScalarTypeAsString());
  }

  // Sort by position along the slice normal (row x col).
  const dvec3 normal = glm::normalize(glm::cross(row, col));
  for (auto& s : slices) s.key = glm::dot(s.position, normal);
  std::stable_sort(slices.begin(), slices.end(),
                   [](const Slice& a, const Slice& b) { return a.key < b.key; });
  for (std::size_t k = 1; k < slices.size(); ++k)
    if (std::abs(slices[k].key - slices[k - 1].key) < 1e-4)
      fail("InconsistentSeries", "{} and {}: two slices at the same position",
           slices[k - 1].file.string(), slices[k].file.string());

  const std::size_t nz = slices.size();
  const std::size_t n = checked_voxel_count({dims[0], dims[1], (long long)nz}, source);
  const std::size_t slice_voxels = std::size_t(dims[0]) * dims[1];
  const std::size_t slice_bytes = slice_voxels * scalar_size(type);
  std::vector<uint8_t> data(n * scalar_size(type));
  for (std::size_t k = 0; k < nz; ++k) {
    if (slices[k].pixels.size() != slice_bytes)
      fail(slices[k].pixels.size() < slice_bytes ? "TruncatedFile" : "MalformedFile",
           "{}: {} pixel bytes, need {}", slices[k].file.string(), slices[k].pixels.size(),
           slice_bytes);
    std::memcpy(data.data() + k * slice_bytes, slices[k].pixels.data(), slice_bytes);
    std::vector<char>().swap(slices[k].pixels);
  }

  Volume v;
  v.source = source;
  v.format = fmt::format("DICOM series ({} files)", nz);
  v.dims = {int(dims[0]), int(dims[1]), int(nz)};
  Samples s;
  s.type = type;
  s.data = data.data();
  s.count = n;
  s.scale_source = "RescaleSlope/RescaleIntercept";
  bool same_rescale = true;
  for (const auto& sl : slices)
    if (sl.slope != slices[0].slope || sl.inter != slices[0].inter) same_rescale = false;
  if (same_rescale) {
    s.slope = slices[0].slope;
    s.inter = slices[0].inter;
  } else {
    for (const auto& sl : slices) s.per_slice.emplace_back(sl.slope, sl.inter);
    s.slice_voxels = slice_voxels;
  }
  if (pf.GetBitsStored() < pf.GetBitsAllocated() && pf.GetPixelRepresentation() == 0 &&
      pf.GetBitsStored() < 32)
    s.mask = (1u << pf.GetBitsStored()) - 1u;
  encode_samples(v, s, options);

  // Geometry: x along the row direction, y along the column direction, z the mean stacking
  // vector (first to last slice position over nz - 1 steps).
  const bool sz_ok = sz > 0 && std::isfinite(sz);
  dvec3 stack = normal * (sz_ok ? sz : 1.0);
  if (nz > 1) {
    stack = (slices.back().position - slices.front().position) / double(nz - 1);
    for (std::size_t k = 1; k < nz; ++k)
      v.slice_steps.push_back(glm::length(slices[k].position - slices[k - 1].position));
    std::vector<double> sorted = v.slice_steps;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted.size() % 2
                              ? sorted[sorted.size() / 2]
                              : 0.5 * (sorted[sorted.size() / 2 - 1] + sorted[sorted.size() / 2]);
    const double lo = sorted.front(), hi = sorted.back();
    const double tol = std::max(0.01, 0.01 * median);
    v.spacing = dvec3(sx, sy, median);
    if (hi - lo > tol) {
      v.irregular_spacing = true;
      v.notes.push_back(fmt::format(
          "irregular slice spacing: steps {:.2f}..{:.2f} mm (median {:.4g} mm); the correction "
          "uses the mean step {:.4g} mm, slices are not resampled",
          lo, hi, median, glm::length(stack)));
    }
    const double cosang = std::clamp(glm::dot(stack, normal) / glm::length(stack), -1.0, 1.0);
    const double tilt = std::acos(std::abs(cosang)) * 180.0 / M_PI;
    if (tilt > 0.01) {
      v.gantry_tilt_deg = tilt;
      v.notes.push_back(fmt::format(
          "gantry tilt {:.2f} deg: stacking direction is not the slice normal; the shear is in "
          "the correction matrix{}",
          tilt,
          have_tilt_tag ? fmt::format(" (GantryDetectorTilt tag {:g} deg)", tilt_tag)
                        : std::string()));
    }
  } else {
    v.spacing = dvec3(sx, sy, sz_ok ? sz : 1.0);
    v.notes.push_back("single slice: z step taken from the slice spacing/thickness");
  }
  v.correction = make_correction(row * sx, col * sy, stack, slices.front().position);
  v.notes.push_back("object space: DICOM patient coordinates (LPS, mm)");
  if (!same_rescale) v.notes.push_back("RescaleSlope/Intercept differ between slices");
  if (skipped_count)
    v.notes.push_back(fmt::format("{} non-image DICOM object{} skipped: {}", skipped_count,
                                  skipped_count == 1 ? "" : "s", skipped_text));
  if (no_preamble)
    v.notes.push_back(
        "file(s) without the 128-byte preamble and 'DICM' (ACR-NEMA style) read as a data set "
        "from byte 0");
  v.validate();
  return v;
}

}  // namespace vpsim
