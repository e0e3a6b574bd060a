#include "conversion_chain.hpp"

#include <cstdint>
#include <cstring>

namespace sootfit::io::instrument {
namespace {

std::uint64_t big_endian(const unsigned char* p, std::size_t bytes) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < bytes; ++i) v = (v << 8) | p[i];
  return v;
}

double decode(const unsigned char* p, RawType type) {
  switch (type) {
    case RawType::Int16: return static_cast<std::int16_t>(static_cast<std::uint16_t>(big_endian(p, 2)));
    case RawType::UInt16: return static_cast<double>(big_endian(p, 2));
    case RawType::Int32: return static_cast<std::int32_t>(static_cast<std::uint32_t>(big_endian(p, 4)));
    case RawType::UInt32: return static_cast<double>(big_endian(p, 4));
    case RawType::Float32: {
      const auto bits = static_cast<std::uint32_t>(big_endian(p, 4));
      float f;
      std::memcpy(&f, &bits, 4);
      return f;
    }
    case RawType::Float64: {
      const std::uint64_t bits = big_endian(p, 8);
      double d;
      std::memcpy(&d, &bits, 8);
      return d;
    }
  }
  return 0.0;
}

constexpr int kMaxChain = 16;  // slots in a chain; more means a cycle

}  // namespace

ConversionChain::ConversionChain(const Properties& props, const std::string& prefix) : props_(props), prefix_(prefix) {
  const std::string encoder = props.has(prefix + "data.encoder.type") ? prefix + "data.encoder." : prefix + "encoder.";
  const auto encoder_type = props.get(encoder + "type");
  const std::string data_type = props.get(prefix + "data.type").value_or(props.get(prefix + "type").value_or(""));
  if (encoder_type) {
    const std::string& t = *encoder_type;
    raw_type_ = t == "signedshort" ? RawType::Int16
                : t == "unsignedshort" ? RawType::UInt16
                : t == "signedinteger" ? RawType::Int32
                : t == "unsignedinteger" ? RawType::UInt32
                : t == "float" || t == "signedfloat" ? RawType::Float32
                : t == "double" ? RawType::Float64
                : (props.fail(encoder + "type", "unknown encoder " + t +
                                                    "; known: signedshort, unsignedshort, signedinteger, "
                                                    "unsignedinteger, float, double"),
                   RawType::Int16);
    encoder_multiplier_ = props.number(encoder + "scaling.multiplier");
    encoder_offset_ = props.number(encoder + "scaling.offset");
  } else if (data_type == "float" || data_type == "float-data") {
    raw_type_ = RawType::Float32;
  } else if (data_type == "double" || data_type == "double-data") {
    raw_type_ = RawType::Float64;
  } else {
    props.fail(encoder + "type", "no encoder, and the data type " + (data_type.empty() ? "is not given" : data_type) +
                                     " is not float or double");
  }
  base_ = props.get(prefix + "conversion-set.conversions.base").value_or("volts");
  default_ = props.get(prefix + "conversion-set.conversions.default").value_or(base_);
}

std::size_t ConversionChain::raw_bytes() const {
  switch (raw_type_) {
    case RawType::Int16:
    case RawType::UInt16: return 2;
    case RawType::Float64: return 8;
    default: return 4;
  }
}

bool ConversionChain::defined(const std::string& slot) const {
  if (slot == base_) return true;
  return props_.get(prefix_ + "conversion-set.conversion." + slot + ".defined").value_or("false") == "true";
}

std::optional<LinearStep> ConversionChain::step(const std::string& slot) const {
  if (slot == base_ || !defined(slot)) return std::nullopt;
  const std::string key = prefix_ + "conversion-set.conversion." + slot + ".";
  const std::string style = props_.get(key + "scaling.style").value_or("offsetmultiplier");
  if (props_.get(key + "scaling.type").value_or("linear") != "linear" || style != "offsetmultiplier")
    props_.fail(key + "scaling.type", "only linear offset-multiplier conversions are read");
  return LinearStep{slot, props_.text(key + "base-calibration-slot"), props_.number(key + "scaling.multiplier"),
                    props_.number(key + "scaling.offset")};
}

std::vector<double> ConversionChain::convert(const std::string& data, std::size_t n, const std::string& slot) const {
  std::vector<LinearStep> steps;  // from the slot back to the base
  for (std::string s = slot; s != base_;) {
    const auto st = step(s);
    if (!st)
      props_.fail(prefix_ + "conversion-set.conversion." + s + ".defined",
                  "the conversion to '" + s + "' is not defined in the file");
    if (static_cast<int>(steps.size()) == kMaxChain)
      props_.fail(prefix_ + "conversion-set.conversion." + slot, "the conversion chain does not reach the base slot");
    s = st->from;
    steps.push_back(*st);
  }
  const std::size_t width = raw_bytes();
  if (data.size() / width < n) props_.fail("", "the channel's data holds fewer than " + std::to_string(n) + " values");
  std::vector<double> out(n);
  const auto* bytes = reinterpret_cast<const unsigned char*>(data.data());
  for (std::size_t i = 0; i < n; ++i) {
    double v = encode(decode(bytes + i * width, raw_type_));
    for (auto it = steps.rbegin(); it != steps.rend(); ++it) v = v * it->multiplier + it->offset;
    out[i] = v;
  }
  return out;
}

}  // namespace sootfit::io::instrument
