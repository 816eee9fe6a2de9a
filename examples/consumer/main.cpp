// The smallest use of the installed library: describe one scan with DSC and Scan Context, keep
// the DSC key in a place database and look it up again.
//
//   dsc_consumer SCAN [MODEL] [OUT.dscd]      (MODEL "" for the default)
//
// MODEL defaults to DscMethod::default_model_path(): $DSC_MODEL, else the shipped model of the
// install the program was compiled against (find_package(dsc); dsc/resources.hpp).
//
// Prints the descriptor sizes, the L2 norm of the DSC key and the database's best match; with
// OUT, writes the DSC descriptor in the format of `dsc describe` (frame 0), so the two can be
// compared byte for byte.
#include <cmath>
#include <cstdio>
#include <exception>

#include "dsc/baselines.hpp"
#include "dsc/database.hpp"
#include "dsc/descriptor_file.hpp"
#include "dsc/dsc_method.hpp"
#include "dsc/error.hpp"
#include "dsc/io.hpp"
#include "dsc/resources.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: dsc_consumer SCAN [MODEL] [OUT.dscd]\n");
    return 2;
  }
  try {
    const dsc::PointCloud cloud = dsc::io::read_cloud(argv[1]);
    const auto dsc_method = dsc::DscMethod::load(argc > 2 && *argv[2] ? std::filesystem::path(argv[2]) : dsc::DscMethod::default_model_path());
    const dsc::Descriptor d = dsc_method.describe(cloud);
    const dsc::Descriptor sc = dsc::make_baseline("sc")->describe(cloud);

    double norm = 0;
    for (float v : d.key) norm += double(v) * v;
    dsc::Database db(d.key.size());
    db.add(d.key, /*frame=*/7, /*time=*/0.0);
    const auto match = db.query(d.key, 1);
    std::printf("points %zu\ndsc %zu values, key norm %.6f\nsc %zu values\nbest match frame %lld at %.6f\n",
                cloud.points.size(), d.values.size(), std::sqrt(norm), sc.values.size(),
                static_cast<long long>(match.at(0).frame), match.at(0).distance);
    if (argc > 3) {
      dsc::io::DescriptorFile file;
      file.method = dsc_method.name();
      file.append(0, d);
      dsc::io::write_descriptor_file(argv[3], file);
    }
    return 0;
  } catch (const dsc::Error& e) {
    std::fprintf(stderr, "dsc_consumer: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dsc_consumer: internal error: %s\n", e.what());
    return 1;
  }
}
