#include "sootfit/fit/forward_run.hpp"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>

#include "sootfit/core/byte_buffer.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/core/sha256.hpp"
#include "sootfit/io/scene_reader.hpp"

namespace sootfit::fit {

void RunOutcome::rethrow() const {
  switch (status) {
    case RunStatus::BadInput:
      throw InputError(error_file, error_where, error_problem);
    case RunStatus::Unstable:
      throw InstabilityError(error_problem);
    default:
      return;
  }
}

void RunOutcome::rethrow_bad_input() const {
  if (status == RunStatus::BadInput) rethrow();
}

afm::Scene request_scene(const RunRequest& r) {
  afm::Scene s = io::read_scene_json(r.document, r.scene_path, r.scene_text, r.set_keys, r.set_by);
  if (!s.tip) throw InputError(r.scene_path, "tip", "a fitted scene needs a tip and a protocol");
  if (s.quasi_static && r.time_axis) {
    throw InputError(r.fit_path, "curve " + r.curve_file,
                     "the scene's quasi-static protocol has no time axis: map the curve on \"axis\": \"displacement\"");
  }
  return s;
}

RunOutcome execute(const RunRequest& request, const std::atomic<bool>* stop) {
  RunOutcome out;
  try {
    const afm::Scene scene = request_scene(request);
    afm::Experiment experiment(scene);
    afm::RunOptions options;
    options.stop = stop;
    afm::ExperimentResult run = experiment.run(options);
    if (!run.complete) {
      out.status = RunStatus::Interrupted;
      return out;
    }
    out.result.curve = std::move(run.curve);
    out.result.breaks = std::move(run.breaks);
    out.result.steps_done = run.steps_done;
    out.result.wall_seconds = run.wall_seconds;
    out.result.quasi_static = run.quasi_static;
    out.result.unrelaxed_steps = run.unrelaxed_steps;
  } catch (const InputError& e) {
    out.status = RunStatus::BadInput;
    out.error_file = e.file();
    out.error_where = e.where();
    out.error_problem = e.problem();
  } catch (const InstabilityError& e) {
    out.status = RunStatus::Unstable;
    out.error_problem = e.what();
  }
  return out;
}

namespace {

constexpr std::uint32_t kRequestTag = 0x52514631;  // "RQF1"
constexpr std::uint32_t kOutcomeTag = 0x4f434631;  // "OCF1"

void check_tag(ByteReader& in, std::uint32_t tag, const char* what) {
  if (in.get<std::uint32_t>() != tag) throw std::runtime_error(std::string("not a forward-run ") + what);
}

}  // namespace

std::string encode(const RunRequest& r) {
  ByteWriter out;
  out.put(kRequestTag);
  out.put_string(r.scene_path);
  out.put_string(r.scene_text);
  out.put_string(r.set_by);
  out.put_string(r.document.dump());
  out.put<std::uint64_t>(r.set_keys.size());
  for (const std::string& k : r.set_keys) out.put_string(k);
  out.put<std::uint8_t>(r.time_axis);
  out.put_string(r.fit_path);
  out.put_string(r.curve_file);
  out.put_string(r.label);
  return out.take();
}

RunRequest decode_request(const std::string& bytes) {
  ByteReader in(bytes);
  check_tag(in, kRequestTag, "request");
  RunRequest r;
  r.scene_path = in.get_string();
  r.scene_text = in.get_string();
  r.set_by = in.get_string();
  r.document = nlohmann::json::parse(in.get_string());
  const std::uint64_t keys = in.get<std::uint64_t>();
  for (std::uint64_t k = 0; k < keys; ++k) r.set_keys.push_back(in.get_string());
  r.time_axis = in.get<std::uint8_t>() != 0;
  r.fit_path = in.get_string();
  r.curve_file = in.get_string();
  r.label = in.get_string();
  return r;
}

std::string encode(const RunOutcome& o) {
  ByteWriter out;
  out.put(kOutcomeTag);
  out.put(static_cast<std::uint8_t>(o.status));
  out.put_string(o.error_file);
  out.put_string(o.error_where);
  out.put_string(o.error_problem);
  const afm::ExperimentResult& r = o.result;
  out.put<std::uint64_t>(r.curve.size());
  for (const afm::CurveSample& s : r.curve) {
    out.put(s.time_s);
    out.put(s.tip_z_m);
    out.put(s.base_z_m);
    out.put(s.force_tip_N);
    out.put(s.force_apparent_N);
    out.put(s.relax_steps);
    out.put<std::uint8_t>(s.relaxed);
    out.put<std::int32_t>(s.event);
  }
  out.put<std::uint64_t>(r.breaks.size());
  for (const dem::NeckBreak& b : r.breaks) {
    out.put(b.time_s);
    out.put<std::int32_t>(b.i);
    out.put<std::int32_t>(b.j);
    out.put(b.energy_J);
    out.put(b.e_crit_J);
  }
  out.put<std::uint64_t>(r.steps_done);
  out.put(r.wall_seconds);
  out.put<std::uint8_t>(r.quasi_static);
  out.put<std::uint64_t>(r.unrelaxed_steps);
  return out.take();
}

RunOutcome decode_outcome(const std::string& bytes) {
  ByteReader in(bytes);
  check_tag(in, kOutcomeTag, "outcome");
  RunOutcome o;
  const std::uint8_t status = in.get<std::uint8_t>();
  if (status > static_cast<std::uint8_t>(RunStatus::BadInput)) throw std::runtime_error("unknown forward-run status");
  o.status = static_cast<RunStatus>(status);
  o.error_file = in.get_string();
  o.error_where = in.get_string();
  o.error_problem = in.get_string();
  afm::ExperimentResult& r = o.result;
  const std::uint64_t samples = in.get<std::uint64_t>();
  if (samples > bytes.size()) throw std::runtime_error("truncated data");
  r.curve.resize(samples);
  for (afm::CurveSample& s : r.curve) {
    s.time_s = in.get<double>();
    s.tip_z_m = in.get<double>();
    s.base_z_m = in.get<double>();
    s.force_tip_N = in.get<double>();
    s.force_apparent_N = in.get<double>();
    s.relax_steps = in.get<std::uint64_t>();
    s.relaxed = in.get<std::uint8_t>() != 0;
    s.event = in.get<std::int32_t>();
  }
  const std::uint64_t breaks = in.get<std::uint64_t>();
  if (breaks > bytes.size()) throw std::runtime_error("truncated data");
  r.breaks.resize(breaks);
  for (dem::NeckBreak& b : r.breaks) {
    b.time_s = in.get<double>();
    b.i = in.get<std::int32_t>();
    b.j = in.get<std::int32_t>();
    b.energy_J = in.get<double>();
    b.e_crit_J = in.get<double>();
  }
  r.steps_done = in.get<std::uint64_t>();
  r.wall_seconds = in.get<double>();
  r.quasi_static = in.get<std::uint8_t>() != 0;
  r.unrelaxed_steps = in.get<std::uint64_t>();
  if (!in.done()) throw std::runtime_error("trailing bytes after a forward-run outcome");
  return o;
}

const std::string& program_identity() {
  static const std::string identity = [] {
    std::ifstream exe("/proc/self/exe", std::ios::binary);
    Sha256 h;
    char chunk[1 << 16];
    bool read_any = false;
    while (exe.read(chunk, sizeof chunk) || exe.gcount() > 0) {
      h.add(std::string_view(chunk, static_cast<std::size_t>(exe.gcount())));
      read_any = true;
    }
    if (read_any) return h.hex();
    // Without its own executable to read, a process shares no cache entry with any other.
    std::random_device random;
    return "unreadable-executable-" + std::to_string(random()) + "-" + std::to_string(random());
  }();
  return identity;
}

std::string run_key(const RunRequest& r) {
  Sha256 h;
  const auto field = [&](std::string_view s) {
    h.add(std::to_string(s.size())).add(":").add(s);
  };
  field(program_identity());
  field(r.scene_path);
  field(r.document.dump());
  field(r.time_axis ? "time" : "displacement");
  const nlohmann::json* aggregate = r.document.contains("aggregate") ? &r.document["aggregate"] : nullptr;
  if (aggregate && aggregate->is_object() && aggregate->contains("file") && (*aggregate)["file"].is_string()) {
    const std::filesystem::path file =
        std::filesystem::path(r.scene_path).parent_path() / (*aggregate)["file"].get<std::string>();
    std::ifstream in(file, std::ios::binary);
    field(std::string(std::istreambuf_iterator<char>(in), {}));
  }
  return h.hex();
}

}  // namespace sootfit::fit
