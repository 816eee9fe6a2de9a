#pragma once
// Where dsc finds what it ships: the models (share/dsc/models) and the data (share/dsc/data: the
// KITTI odometry ground truth and SSC pair lists, the built-in trajectories demo and val-city).
//
// Order, for every lookup: an explicit path the caller passes (a CLI option) wins; then the
// environment (DSC_MODEL: a model file, DSC_DATA: a data folder); then the share/dsc folder of
// the install prefix, found from where the running code lives: the first of the library that
// holds this code (a shared libdsc, the Python module) and the running executable whose
// ancestor folder (up to four levels up) holds share/dsc; last the share/dsc of the install a
// program was compiled against (below). An installed tree (P/bin/dsc, P/lib/..., P/share/dsc)
// and the build tree (build/bin/dsc, build/share/dsc linked to the source tree's models/ and
// data/) are found the same way. No path of the build machine is compiled into dsc itself.
#include <filesystem>
#include <string>
#include <vector>

namespace dsc {

// The share/dsc folder found next to the running code; empty when there is none.
std::filesystem::path shipped_resource_dir();

// shipped_resource_dir() / "data" (empty when there is none): what ships with dsc, whatever
// DSC_DATA says.
std::filesystem::path shipped_data_dir();

// The data folder: $DSC_DATA when set and not empty, else shipped_data_dir(). Layout:
// kitti/sequences/NN/{poses,times,calib}.txt, kitti/ssc_pairs/neg_K/NN.txt, demo/, val-city/.
// (A folder of the same layout, e.g. a full KITTI odometry download, may stand in for it.)
std::filesystem::path data_dir();

// A shipped model file: $DSC_MODEL when set and not empty, else
// shipped_resource_dir() / "models" / name (the first search root's when none exists). The file
// may not exist: callers say so, naming model_search_description().
std::filesystem::path model_path(const std::string& name = "dsc-default.dscm");

// One line naming where models are looked for, for error messages.
std::string model_search_description();
// The same for the shipped data (shipped_data_dir()).
std::string data_search_description();

// The folders shipped_resource_dir() looks in, in order (for messages and tests).
std::vector<std::filesystem::path> resource_search_roots();

// Adds `share_dir` (an install's P/share/dsc) to the end of resource_search_roots(). Returns true.
bool add_install_resource_dir(const std::filesystem::path& share_dir);

}  // namespace dsc

// A program linked statically against an install sits anywhere, so the running code's location
// says nothing of the install: the CMake package (dsc::dsc) defines DSC_INSTALL_SHARE_DIR,
// P/share/dsc of the prefix it was found in, for the programs compiled against it, and this
// header registers it once at start-up (before main). With pkg-config a program passes it
// itself: -DDSC_INSTALL_SHARE_DIR="\"$(pkg-config --variable=datadir dsc)\"" (a quoted define
// in the .pc file's Cflags would reach the compiler with its backslashes from a shell's $(...)).
#ifdef DSC_INSTALL_SHARE_DIR
namespace dsc::detail {
inline const bool install_share_dir_registered = add_install_resource_dir(DSC_INSTALL_SHARE_DIR);
}  // namespace dsc::detail
#endif
