// Status codes of the host API and the mapping of vpsim's refusal codes onto them.
#include <fmt/format.h>

#include <new>
#include <utility>

#include "sim/error.h"
#include "testbench/vli/vli.h"
#include "testbench/vli/vli_internal.h"

namespace vpsim::vli {
namespace {

// Every refusal code raised in the sources (vli_status_test scans them) and its status.
const std::map<std::string, Status>& code_table() {
  static const std::map<std::string, Status> table = [] {
    std::map<std::string, Status> t;
    auto add = [&t](Status s, std::initializer_list<const char*> codes) {
      for (const char* c : codes) t.emplace(c, s);
    };
    add(Status::NotSupported, {"NotSupported"});
    add(Status::BadArgument,
        {"BadArgument", "BadBlend", "BadCropBox", "BadCutPlane", "TooManyCutPlanes", "BadLight",
         "BadModulation", "BadOption",
         "BadOverride", "BadParam", "BadReferenceSpacing", "BadSamplingFactor", "BadThreshold",
         "BadValue", "ConflictingKeys", "DuplicateKey", "DuplicateParam", "ErtNeedsFrontToBack",
         "MissingKey", "UnknownKey", "ValueOutOfRange", "NonFiniteValue", "ParamOutOfRange",
         "ModeUnavailable", "Usage", "BadDatapath", "BadStage", "FixedRange", "BadClock",
         "BadTiming", "UnknownAddressMap", "UnknownLayout", "UnknownRowPolicy",
         "UnknownScheduler", "UnknownPart", "BadLayout", "BadStatName", "UnknownStat",
         "DuplicateStat", "ImageSizeMismatch", "SizeMismatch", "BufferTooSmall", "BadThreads",
         "OutOfRange", "BadDepthBuffer", "BadColourLayer", "DepthNeedsFrontToBack"});
    add(Status::InvalidVolume, {"InvalidVolume", "BadField", "FieldAliases", "NoVolume",
                                "IrregularSliceSpacing", "InconsistentSeries", "MultipleSeries",
                                "ImpossibleSize"});
    add(Status::BadFile, {"MalformedFile", "TruncatedFile", "UnsupportedFormat", "UnsupportedType",
                          "FileNotFound", "MissingFile", "ReadError", "CantRead", "CantWrite",
                          "ImageIO", "NotFound", "WriteFailed", "EmptyMesh"});
    add(Status::TooLarge, {"TooLarge"});
    add(Status::CantSubsample, {"CantSubsample"});
    add(Status::TransformError, {"SingularTransform", "NonFiniteMatrix", "NonAffineMatrix",
                                 "PerspectiveUnsupported", "EmptyViewport"});
    add(Status::ClassifierError, {"BadClassifier", "EmptyTable", "TableIndex"});
    add(Status::ModelError,
        {"ModelError", "Deadlock", "UnwrittenMemory", "TimingViolation", "PipelineOverrun",
         "NoStore", "BadAddress", "BadRequest", "BadCompletion", "IllegalCommand", "DataMismatch",
         "StatsMismatch", "VcdLate", "VcdTime"});
    // The command stream (docs/command-stream.md) and the USB board link.
    add(Status::LinkError,
        {"BadMagic", "BadVersion", "BadLength", "BadCrc", "Truncated", "BadSequence",
         "DroppedPacket", "NoResponse", "BadResponse", "UnknownOpcode", "BadRegister",
         "RegisterRange", "BadDmaAddress", "BadDmaSpace", "NoTable", "BadTableEntry", "BadStream",
         "NotStarted", "WrongChip", "BadDepthInput",
         "NoBoard", "AmbiguousBoard", "UsbError", "BoardMismatch"});
    add(Status::OutOfMemory, {"OutOfMemory"});
    add(Status::Internal, {"Internal", "OpenGLUnavailable", "OpenGLError"});
    return t;
  }();
  return table;
}

}  // namespace

const char* status_name(Status s) {
  switch (s) {
    case Status::OK:
      return "OK";
    case Status::NotSupported:
      return "NotSupported";
    case Status::BadArgument:
      return "BadArgument";
    case Status::InvalidVolume:
      return "InvalidVolume";
    case Status::BadFile:
      return "BadFile";
    case Status::TooLarge:
      return "TooLarge";
    case Status::CantSubsample:
      return "CantSubsample";
    case Status::TransformError:
      return "TransformError";
    case Status::ClassifierError:
      return "ClassifierError";
    case Status::ModelError:
      return "ModelError";
    case Status::LinkError:
      return "LinkError";
    case Status::OutOfMemory:
      return "OutOfMemory";
    case Status::Internal:
      return "Internal";
  }
  return "Internal";
}

Status status_of_code(const std::string& code) {
  const auto it = code_table().find(code);
  return it == code_table().end() ? Status::Internal : it->second;
}

bool is_known_code(const std::string& code) {
  return code_table().count(code) != 0;
}

Result Result::not_supported(const std::string& what) {
  return {Status::NotSupported, "NotSupported",
          what + " is not modelled by vpsim yet (docs/host-api.md, Not supported yet)"};
}

Result fail_result(const std::string& code, const std::string& message) {
  return {status_of_code(code), code, message};
}

Result guarded(const std::function<void()>& call) {
  try {
    call();
    return {};
  } catch (const Error& e) {
    return fail_result(e.code(), e.what());
  } catch (const std::bad_alloc&) {
    return {Status::OutOfMemory, "OutOfMemory", "the host could not allocate a buffer"};
  } catch (const std::exception& e) {
    return {Status::Internal, "Internal",
            std::string(e.what()) + " (an unexpected failure; please report it)"};
  }
}

// Control characters escaped; UTF-8 passes as it is (YAML text is UTF-8).
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20 || c == 0x7f) {
      out += fmt::format("\\x{:02x}", c);
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

}  // namespace vpsim::vli
