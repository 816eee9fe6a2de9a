// `dsc describe`: DSC descriptors of one scan file or of every frame of a recording (KITTI folder,
// folder of scans, ROS 1 / ROS 2 / MCAP bag, MulRan, NCLT: dsc/sources.hpp), written to one
// descriptor file (include/dsc/descriptor_file.hpp).
//
//   dsc describe --input ../shared/data/kitti/sequences/00 --allow-sparse --out 00.dscd
//   dsc describe --input drive.bag --topic /velodyne_points --out drive.dscd
//   dsc describe --model my.dscm --input scan.pcd --out scan.dscd
//   dsc describe --random-init 1 --input scan.bin --out scan.dscd    # untrained network
//   dsc describe --method pointnetvlad --input scan.bin --out scan.dscd  # another method of dsc eval
//
// The model: --model FILE, else $DSC_MODEL, else share/dsc/models/dsc-default.dscm of the install
// prefix or build tree (dsc/resources.hpp). Frames are described by --threads worker threads (each describe() runs on
// one thread). Bad input: exit 2 and no output file; the output is written atomically at the end.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

#include "cli.hpp"
#include "dsc/files.hpp"
#include "dsc/descriptor_file.hpp"
#include "dsc/dsc_method.hpp"
#include "dsc/error.hpp"
#include "dsc/method_registry.hpp"
#include "dsc/resources.hpp"
#include "dsc/sources.hpp"

namespace {

struct DescribeArgs {
  std::string method = "dsc";
  std::string model;
  std::string pointnetvlad_model;
  std::optional<std::uint64_t> random_init;
  dsc::cli::InputArgs input;
  std::string out;
  int threads = 1;
};

dsc::DscMethod open_dsc(const DescribeArgs& a);

dsc::MethodPtr open_method(const DescribeArgs& a) {
  if (a.method != "dsc") {
    dsc::MethodOptions mo;
    mo.model = a.model;
    mo.pointnetvlad_model = a.pointnetvlad_model;
    mo.random_init_seed = a.random_init;
    return dsc::make_method(a.method, mo);
  }
  return std::make_shared<dsc::DscMethod>(open_dsc(a));
}

dsc::DscMethod open_dsc(const DescribeArgs& a) {
  if (a.random_init) return dsc::DscMethod::random_init(*a.random_init);
  const std::filesystem::path path = a.model.empty() ? dsc::DscMethod::default_model_path() : std::filesystem::path(a.model);
  if (!std::filesystem::exists(path))
    throw dsc::file_error(path.string(), "DSC model not found (" + dsc::model_search_description() +
                                             "; or train one with `dsc train`, or use --random-init SEED for an "
                                             "untrained network)");
  return dsc::DscMethod::load(path);
}

int run_describe(const DescribeArgs& a) {
  if (a.threads < 1) throw dsc::Error("describe: --threads must be at least 1");
  dsc::set_num_threads(1);
  dsc::check_output(a.out);  // before the model is loaded and every frame described
  const dsc::MethodPtr method = open_method(a);
  const auto t0 = std::chrono::steady_clock::now();
  dsc::io::DescriptorFile file;
  file.method = method->name();

  const dsc::sources::OpenedSource in = dsc::cli::open_inputs(a.input).front();
  const dsc::FrameSource& seq = *in.source;
  if (seq.size() == 0) throw dsc::file_error(a.input.paths.front(), "no frames");
  // A method that pools over the previous frames (locus) gets them, with the recording's poses.
  const int history = seq.trajectory().size() == seq.size() ? method->past_frames() : 0;
  if (method->past_frames() > 0 && history == 0)
    std::fprintf(stderr, "note: %s has no pose per frame: %s describes each frame without its previous frames\n",
                 seq.name().c_str(), method->name().c_str());
  {
    std::vector<dsc::Descriptor> out(seq.size());
    std::atomic<std::size_t> next{0}, done{0};
    std::mutex mutex;
    std::exception_ptr error;
    dsc::cli::ProgressBar bar("describe " + seq.name());
    auto work = [&] {
      for (std::size_t i; (i = next++) < seq.size();) {
        try {
          out[i] = history > 0 ? method->describe_with_past(seq.frame(i), dsc::past_frames(seq, i, history))
                               : method->describe(seq.frame(i));
        } catch (...) {
          std::lock_guard<std::mutex> lock(mutex);
          if (!error) error = std::current_exception();
          next = seq.size();
          return;
        }
        const std::size_t d = ++done;
        std::lock_guard<std::mutex> lock(mutex);
        if (seq.size() > 1) bar(d, seq.size(), "");
      }
    };
    std::vector<std::thread> pool;
    const int n = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(a.threads), seq.size()));
    for (int t = 1; t < n; ++t) pool.emplace_back(work);
    work();
    for (auto& t : pool) t.join();
    bar.finish();
    if (error) std::rethrow_exception(error);
    for (std::size_t i = 0; i < seq.size(); ++i)
      file.append(in.original_index.empty() ? i : in.original_index[i], out[i]);
  }
  dsc::io::write_descriptor_file(a.out, file);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%zu descriptor%s (%u x %u) in %.2f s (%.2f ms a frame) -> %s\n", file.size(), file.size() == 1 ? "" : "s",
              file.rows, file.cols, s, 1e3 * s / static_cast<double>(file.size()), a.out.c_str());
  return 0;
}

}  // namespace

DSC_COMMAND("describe", "DSC descriptors of a scan file or of every frame of a recording", [](CLI::App& sub) {
  auto a = std::make_shared<DescribeArgs>();
  sub.add_option("--method", a->method,
                 "dsc, or another method of dsc eval --methods (pointnetvlad: the PointNetVLAD baseline, "
                 "docs/baselines.md)")
      ->capture_default_str();
  sub.add_option("--pointnetvlad-model", a->pointnetvlad_model,
                 "PointNetVLAD model file (default: $DSC_POINTNETVLAD_MODEL, else the shipped "
                 "share/dsc/models/pointnetvlad.dscm)");
  auto* model = sub.add_option("--model", a->model,
                               "DSC model file (default: $DSC_MODEL, else the shipped share/dsc/models/dsc-default.dscm)");
  sub.add_option("--random-init", a->random_init, "Use an untrained network with random weights from SEED")
      ->excludes(model);
  dsc::cli::add_input_options(sub, a->input);
  sub.get_option("--input")->required();
  sub.add_option("--out", a->out, "Descriptor file to write")->required();
  sub.add_option("--threads", a->threads, "Worker threads (frames described in parallel)")->capture_default_str();
  return [a] { return run_describe(*a); };
});
