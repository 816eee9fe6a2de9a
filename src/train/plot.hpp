#pragma once
// The training curve PNG (cairo): per-step loss (thin, with a moving average) and per-epoch mean
// loss on the left panel, validation F1max / EP per epoch on the right.
#include <filesystem>
#include <vector>

#include "dsc/train.hpp"

namespace dsc::train {

void write_curve_png(const std::filesystem::path& path, const std::vector<EpochStats>& epochs,
                     const std::vector<float>& step_losses);

}  // namespace dsc::train
