// `khepd log export`: telemetry as CSV and pose tracks in the TUM format
// (one pose a line: "timestamp tx ty tz qx qy qz qw", seconds and metres,
// as read by evo and the TUM RGB-D benchmark tools).
#ifndef KHEP_HOST_LOG_EXPORT_HPP_
#define KHEP_HOST_LOG_EXPORT_HPP_

#include <cstdint>
#include <ostream>

#include "khep/log/klog.hpp"

namespace khep::log {

// Writes one TUM line for a planar pose: time in ms, position in um,
// heading as a binary angle (65536 = one turn, CCW), z = 0, rotation about
// z. Integer inputs and fixed formatting, so equal poses give equal bytes.
void WriteTumLine(std::ostream& out, uint64_t t_ms, int32_t x_um, int32_t y_um, uint16_t heading);

// Every TELEMETRY (binary frames and stock H replies) as one CSV row under
// a header line: t_ms,left_pulses,right_pulses,ir0..ir7,x_um,y_um,heading,
// status,stock. Returns the rows written. Reads r from its start.
uint64_t ExportTelemetryCsv(KlogReader& r, std::ostream& out);

// The firmware's own pose from every binary TELEMETRY, in TUM format, on
// robot time. Stock telemetry has no firmware pose and is skipped. Returns
// the poses written.
uint64_t ExportFirmwareTum(KlogReader& r, std::ostream& out);

}  // namespace khep::log

#endif  // KHEP_HOST_LOG_EXPORT_HPP_
