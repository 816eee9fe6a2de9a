#pragma once
// Shared pieces of the CLI: sub-command registration and the progress bar.
#include <chrono>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <cstdint>
#include <optional>

#include <CLI/CLI.hpp>

#include "dsc/database.hpp"
#include "dsc/method_registry.hpp"
#include "dsc/registration.hpp"
#include "dsc/progress.hpp"
#include "dsc/sources.hpp"

namespace dsc::cli {

// A sub-command adds its options to `sub` and returns the function that runs it (exit code).
using Setup = std::function<std::function<int()>(CLI::App& sub)>;

struct Command {
  std::string name;
  std::string help;
  Setup setup;
};
std::vector<Command>& registry();

struct Registrar {
  Registrar(std::string name, std::string help, Setup setup) {
    registry().push_back({std::move(name), std::move(help), std::move(setup)});
  }
};

// The simulator options of the commands that simulate (eval, loop, simulate): --sim-root,
// --sim-seed, --sensor, --world-profile. Their defaults are eval's, so `dsc simulate --sim NN`
// renders exactly the frames `dsc eval --sim NN` scores.
struct SimArgs {
  std::string root;  // empty: dsc::data_dir() / kitti / sequences (dsc/resources.hpp)
  std::uint64_t seed = 0;
  std::string sensor = "hdl64e";
  std::string world_profile = "kitti";
  std::string frames;  // "first:last" of the trajectory
  // The revisit drive (sources::SimSourceOptions::revisit).
  std::optional<double> revisit_lateral, revisit_yaw, revisit_reverse, road_half_width;
  std::string revisit_sensor;
};
void add_sim_options(CLI::App& sub, SimArgs& a);
// --sensor (and its older spelling --sim-sensor, hidden): one name in every sub-command.
void add_sensor_option(CLI::App& sub, std::string& sensor);
sources::SimSourceOptions sim_source_options(const SimArgs& a);
// The loop pipeline's pieces that `dsc loop` and `dsc ros2` set up alike. `command` names the
// command in errors.
// --registration's value ("point-to-plane" or "gicp") as the algorithm.
RegistrationConfig::Algorithm registration_algorithm(const std::string& name, const std::string& command);
// The method that gives a verification's initial yaw for `method`: none where the method has its
// own (Scan Context's column shift, DSC's yaw signature), else a Scan Context of the scans.
MethodPtr loop_yaw_method(const std::string& method);
// --load-db: the map at `path`, made by `origin`'s method and model (check_map_origin: another is
// an error; a map of unknown origin is loaded with a warning on stderr).
Database load_map(const std::string& path, const MapOrigin& origin);

// Frames A:B of a sequence, B exclusive ("A:" to the end, ":B" from the start, "A" one frame);
// `flag` names the option in the error. An open end is `n`.
std::pair<std::size_t, std::size_t> parse_frame_range(const std::string& text, std::size_t n, const std::string& flag);

// The recording of the commands that read one (describe, eval, loop, info, pairs): --input PATH
// (alias --sequence; eval takes it repeatedly), --format, --topic, --poses, --poses-format,
// --poses-tolerance (dsc/sources.hpp: open_input).
struct InputArgs {
  std::vector<std::string> paths;
  sources::InputOptions options;
};
void add_input_options(CLI::App& sub, InputArgs& a, bool repeatable = false);
// open_input of each path (with a line on stderr for the kinds that take a while to index).
std::vector<sources::OpenedSource> open_inputs(const InputArgs& a);

// The DSC network of the commands that run methods by name (eval, loop): --model, --random-init.
struct ModelArgs {
  std::string model;
  std::string pointnetvlad_model;
  std::optional<std::uint64_t> random_init;
};
void add_model_options(CLI::App& sub, ModelArgs& a);
MethodOptions method_options(const ModelArgs& a);

// A progress bar on stderr (redrawn at most 10 times a second; plain lines when stderr is not
// a terminal). Use as a dsc::ProgressFn.
class ProgressBar {
 public:
  explicit ProgressBar(std::string label);
  void operator()(std::size_t done, std::size_t total, const std::string& status);
  ProgressFn fn();
  void finish();

 private:
  std::string label_;
  std::chrono::steady_clock::time_point start_, last_;
  bool tty_ = false;
  bool drawn_ = false;
  int last_percent_ = -1;
};

}  // namespace dsc::cli

#define DSC_CONCAT_(a, b) a##b
#define DSC_CONCAT(a, b) DSC_CONCAT_(a, b)
// DSC_COMMAND("describe", "help text", [](CLI::App& sub) { ...; return [=] { return 0; }; })
#define DSC_COMMAND(name, help, setup) \
  static ::dsc::cli::Registrar DSC_CONCAT(dsc_command_, __LINE__)(name, help, setup)
