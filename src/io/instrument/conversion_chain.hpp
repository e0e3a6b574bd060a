#pragma once
// The one evaluator of JPK conversion chains. A channel's raw integers (or
// floats) pass its encoder to the base slot (volts, or "absolute" for a
// height sensor); each further slot (distance, force, nominal, calibrated) is
// linear, offset + multiplier x the slot it is based on, as the properties
// define it:
//   <prefix>data.encoder.scaling.{multiplier,offset}   (or <prefix>encoder....)
//   <prefix>conversion-set.conversions.{base,default}
//   <prefix>conversion-set.conversion.<slot>.{defined,base-calibration-slot,scaling.multiplier,scaling.offset}
// where <prefix> is "channel.<name>." or a force map's "lcd-info.<n>.".
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "properties.hpp"

namespace sootfit::io::instrument {

enum class RawType { Int16, UInt16, Int32, UInt32, Float32, Float64 };

struct LinearStep {
  std::string slot;        // the slot this step gives
  std::string from;        // the slot it is based on
  double multiplier = 1.0;
  double offset = 0.0;
};

class ConversionChain {
 public:
  // Reads the channel's encoder and conversions under `prefix` in `props`.
  ConversionChain(const Properties& props, const std::string& prefix);

  RawType raw_type() const { return raw_type_; }
  std::size_t raw_bytes() const;
  const std::string& base_slot() const { return base_; }
  const std::string& default_slot() const { return default_; }
  bool defined(const std::string& slot) const;
  // The step that gives `slot` (nullopt for the base slot or an undefined one).
  std::optional<LinearStep> step(const std::string& slot) const;
  // The channel's big-endian data converted to `slot`; n values.
  std::vector<double> convert(const std::string& data, std::size_t n, const std::string& slot) const;

 private:
  double encode(double raw) const { return raw * encoder_multiplier_ + encoder_offset_; }
  const Properties& props_;
  std::string prefix_;
  RawType raw_type_ = RawType::Int16;
  double encoder_multiplier_ = 1.0, encoder_offset_ = 0.0;
  std::string base_, default_;
};

}  // namespace sootfit::io::instrument
