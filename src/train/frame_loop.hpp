#pragma once
// What the feature cache and the point cache share (internal to src/train): the frame subset's
// part of a cache key, the ground truth of every frame and the parallel loop over frames.
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dsc/frame_source.hpp"
#include "dsc/progress.hpp"

namespace dsc::train {

// The frames to compute (`only`, checked to ascend below n, or all n) into `todo`; returns what
// the subset adds to the cache key ("" for all frames).
std::string frame_subset_key(const std::vector<std::uint32_t>& only, std::size_t n, const std::string& name,
                             std::vector<std::size_t>& todo);
// Camera-0 x, z and time of every frame (0.1 s steps where the source has no times); throws when
// a pose is missing.
void frame_ground_truth(const FrameSource& source, std::vector<Eigen::Vector2d>& positions, std::vector<double>& times);
// work(i, source.frame(i)) for every i in todo on `threads` threads; the first failure stops the
// loop and is thrown as dsc::Error "<source> frame i: ...".
void for_each_frame(const FrameSource& source, const std::vector<std::size_t>& todo, int threads,
                    const ProgressFn& progress, const std::string& label,
                    const std::function<void(std::size_t, const PointCloud&)>& work);

}  // namespace dsc::train
