// Re-encodes a DICOM file in another transfer syntax with GDCM, for the tests that need
// compressed files (the tests do not see GDCM's headers).
#include <gdcmImageChangeTransferSyntax.h>
#include <gdcmImageReader.h>
#include <gdcmImageWriter.h>

#include <sstream>

#include "testbench/volume_io/io_detail.h"

namespace vpsim::io {

std::string dicom_transcode(const std::string& bytes, const std::string& ts_uid, std::string& why) {
  std::istringstream in(bytes);
  gdcm::ImageReader reader;
  reader.SetStream(in);
  if (!reader.Read()) {
    why = "GDCM cannot read the input";
    return {};
  }
  const gdcm::TransferSyntax ts = gdcm::TransferSyntax::GetTSType(ts_uid.c_str());
  if (ts == gdcm::TransferSyntax::TS_END) {
    why = "GDCM does not know the transfer syntax " + ts_uid;
    return {};
  }
  gdcm::ImageChangeTransferSyntax change;
  change.SetTransferSyntax(ts);
  change.SetInput(reader.GetImage());
  if (!change.Change()) {
    why = "GDCM cannot encode " + ts_uid;
    return {};
  }
  std::ostringstream out;
  gdcm::ImageWriter writer;
  writer.SetFile(reader.GetFile());
  writer.SetImage(change.GetOutput());
  writer.SetStream(out);
  if (!writer.Write()) {
    why = "GDCM cannot write " + ts_uid;
    return {};
  }
  return out.str();
}

}  // namespace vpsim::io
