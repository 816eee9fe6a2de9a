// `dsc info PATH`: what dsc sees in a recording: its kind, topics with message counts, frames,
// time span, point fields, points per frame (min / median / max over up to --sample frames
// spread over the recording, or every frame with --all) and whether ground truth was found.
//
//   dsc info drive.bag
//   dsc info scans/ --poses gt.txt --poses-format tum --all
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "cli.hpp"
#include "dsc/error.hpp"
#include "dsc/sources.hpp"

namespace {

struct InfoArgs {
  dsc::cli::InputArgs input;
  std::size_t sample = 50;
  bool all = false;
};

int run_info(const InfoArgs& a) {
  const dsc::sources::OpenedSource o = dsc::cli::open_inputs(a.input).front();
  const dsc::FrameSource& s = *o.source;
  const auto& info = o.info;
  std::printf("path:    %s\nkind:    %s\n", info.path.string().c_str(), info.kind.c_str());
  if (!info.topics.empty()) {
    std::printf("topics:\n");
    for (const auto& t : info.topics)
      std::printf("  %s %-28s %-30s %zu messages\n", t.name == info.topic ? "*" : " ", t.name.c_str(), t.type.c_str(),
                  t.messages);
    std::printf("topic:   %s (read)\n", info.topic.c_str());
  }
  std::printf("frames:  %zu\n", s.size());
  const auto& times = s.trajectory().times;
  if (times.size() == s.size() && !times.empty()) {
    const double span = times.back() - times.front();
    std::printf("time:    %.6f .. %.6f s (%.3f s, %.2f Hz) from %s\n", times.front(), times.back(), span,
                span > 0 ? static_cast<double>(times.size() - 1) / span : 0.0, info.times.c_str());
  } else {
    std::printf("time:    none (tools take frames 0.1 s apart)\n");
  }
  std::string fields;
  for (const auto& f : info.fields) fields += (fields.empty() ? "" : " ") + f;
  std::printf("fields:  %s\n", fields.empty() ? "-" : fields.c_str());
  if (s.size() > 0) {
    const std::size_t k = a.all ? s.size() : std::min(s.size(), std::max<std::size_t>(a.sample, 1));
    std::vector<std::size_t> points;
    dsc::cli::ProgressBar bar("reading frames");
    for (std::size_t j = 0; j < k; ++j) {
      const std::size_t i = k == 1 ? 0 : j * (s.size() - 1) / (k - 1);
      points.push_back(s.frame(i).size());
      if (k > 20) bar(j + 1, k, "");
    }
    bar.finish();
    std::sort(points.begin(), points.end());
    std::printf("points:  %zu / %zu / %zu (min / median / max finite points a frame, over %zu of %zu frames)\n",
                points.front(), points[points.size() / 2], points.back(), k, s.size());
  }
  const auto& traj = s.trajectory();
  if (traj.size() == s.size() && s.size() > 0) {
    double length = 0;
    for (std::size_t i = 1; i < traj.size(); ++i) length += (traj.ground_xz(i) - traj.ground_xz(i - 1)).norm();
    std::printf("poses:   %zu from %s (path %.1f m on the ground plane)\n", traj.size(), info.poses.c_str(), length);
  } else {
    std::printf("poses:   none (give --poses FILE for dsc eval and the loop summary)\n");
  }
  std::printf("id:      %s\n", o.id.c_str());
  return 0;
}

}  // namespace

DSC_COMMAND("info", "What dsc sees in a recording: kind, topics, frames, times, fields, points, poses",
            [](CLI::App& sub) {
              auto a = std::make_shared<InfoArgs>();
              dsc::cli::add_input_options(sub, a->input);
              sub.add_option("path", a->input.paths, "the recording (same as --input)");
              sub.add_option("--sample", a->sample, "frames read for the points-per-frame figures")->capture_default_str();
              sub.add_flag("--all", a->all, "read every frame for the points-per-frame figures");
              return [a] {
                if (a->input.paths.size() != 1) throw dsc::Error("info: give one recording (PATH or --input PATH)");
                return run_info(*a);
              };
            });
