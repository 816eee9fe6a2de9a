// Python bindings of the dsc library (pybind11): `import dsc`.
//
//   import numpy as np, dsc
//   net = dsc.DSC()                        # the shipped model (or DSC(model="file.dscm"))
//   d = net.describe(points)               # (N, 3) / (N, 4) float32 or float64 -> (256,) float32
//   db = dsc.Database(256); db.add(d, frame=0, time=0.0); db.search(d, k=5)
//
// describe() and search() release the GIL; dsc::Error becomes dsc.Error (a ValueError) with the
// library's message. Points enter the library as one contiguous float32 x, y, z, intensity
// array: (N, 4) float32 C-ordered input is copied with one memcpy, anything else converted.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <exception>
#include <limits>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "dsc/baselines.hpp"
#include "dsc/database.hpp"
#include "dsc/descriptor_file.hpp"
#include "dsc/dsc_method.hpp"
#include "dsc/error.hpp"
#include "dsc/eval/metrics.hpp"
#include "dsc/io.hpp"
#include "dsc/loop_closure.hpp"
#include "dsc/loop_pipeline.hpp"
#include "dsc/resources.hpp"
#include "dsc/sources.hpp"

namespace py = pybind11;
using namespace pybind11::literals;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

template <class T>
void fill_points(const py::array& a, dsc::PointCloud& cloud) {
  const auto n = static_cast<std::size_t>(a.shape(0));
  const auto cols = a.shape(1);
  cloud.points.resize(n);
  const auto v = a.unchecked<T, 2>();
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = static_cast<py::ssize_t>(i);
    dsc::Point& p = cloud.points[i];
    p.x = static_cast<float>(v(r, 0));
    p.y = static_cast<float>(v(r, 1));
    p.z = static_cast<float>(v(r, 2));
    p.intensity = cols == 4 ? static_cast<float>(v(r, 3)) : 0.f;
  }
}

// An (N, 3) or (N, 4) float32 / float64 array -> the library's cloud (under the GIL).
dsc::PointCloud to_cloud(const py::array& a) {
  if (a.ndim() != 2 || (a.shape(1) != 3 && a.shape(1) != 4)) {
    std::string shape;
    for (py::ssize_t i = 0; i < a.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(a.shape(i));
    throw dsc::Error("points: expected an (N, 3) or (N, 4) array, got shape (" + shape + ")");
  }
  dsc::PointCloud cloud;
  const bool f32 = py::isinstance<py::array_t<float>>(a), f64 = py::isinstance<py::array_t<double>>(a);
  if (!f32 && !f64) throw dsc::Error("points: expected float32 or float64 values, got " + std::string(py::str(a.dtype())));
  if (f32 && a.shape(1) == 4 && (a.flags() & py::array::c_style)) {
    const auto n = static_cast<std::size_t>(a.shape(0));
    const auto* p = static_cast<const dsc::Point*>(a.data());
    cloud.points.assign(p, p + n);  // the KITTI record layout: one copy
  } else if (f32) {
    fill_points<float>(a, cloud);
  } else {
    fill_points<double>(a, cloud);
  }
  return cloud;
}

// The points of an array already in the library's layout (C-contiguous (N, 4) float32, the KITTI
// record), to be read in place; nullptr for any other array (to_cloud converts those).
const dsc::Point* point_view(const py::array& a) {
  if (a.ndim() == 2 && a.shape(1) == 4 && py::isinstance<py::array_t<float>>(a) && (a.flags() & py::array::c_style))
    return static_cast<const dsc::Point*>(a.data());
  return nullptr;
}

// An (N,) integer array of SemanticKITTI labels -> PointCloud::labels (the class: low 16 bits).
std::vector<std::uint16_t> to_labels(const py::object& labels, std::size_t points) {
  const auto a = py::array_t<std::uint32_t, py::array::c_style | py::array::forcecast>::ensure(labels);
  if (!a || a.ndim() != 1)
    throw dsc::Error("labels: expected an (N,) integer array (SemanticKITTI labels, one per point)");
  if (static_cast<std::size_t>(a.shape(0)) != points)
    throw dsc::Error("labels: " + std::to_string(a.shape(0)) + " labels for " + std::to_string(points) + " points");
  std::vector<std::uint16_t> out(points);
  for (std::size_t i = 0; i < points; ++i) out[i] = static_cast<std::uint16_t>(a.data()[i] & 0xFFFFu);
  return out;
}

// The labels of a scan as an (N,) uint16 array, or None for a scan without them.
py::object labels_array(const dsc::PointCloud& c) {
  if (!c.labelled()) return py::none();
  py::array_t<std::uint16_t> out(static_cast<py::ssize_t>(c.labels.size()));
  std::memcpy(out.mutable_data(), c.labels.data(), c.labels.size() * sizeof(std::uint16_t));
  return std::move(out);
}

py::array_t<float> to_array(const std::vector<float>& v) {
  py::array_t<float> out(static_cast<py::ssize_t>(v.size()));
  std::memcpy(out.mutable_data(), v.data(), v.size() * sizeof(float));
  return out;
}

py::array_t<float> cloud_array(const dsc::PointCloud& c) {
  py::array_t<float> out({static_cast<py::ssize_t>(c.size()), py::ssize_t{4}});
  if (!c.empty()) std::memcpy(out.mutable_data(), c.points.data(), c.size() * sizeof(dsc::Point));
  return out;
}

// The values of a descriptor: (cols,) for one row, else (rows, cols).
py::array_t<float> values_array(const dsc::Descriptor& d) {
  if (d.rows <= 1) return to_array(d.values);
  py::array_t<float> out({static_cast<py::ssize_t>(d.rows), static_cast<py::ssize_t>(d.cols)});
  std::memcpy(out.mutable_data(), d.values.data(), d.values.size() * sizeof(float));
  return out;
}

std::vector<float> key_vector(const py::array_t<float, py::array::c_style | py::array::forcecast>& key) {
  if (key.ndim() != 1) throw dsc::Error("key: expected a 1-D array, got " + std::to_string(key.ndim()) + " dimensions");
  return std::vector<float>(key.data(), key.data() + key.size());
}

// describe() over several clouds on `threads` threads; results in input order.
std::vector<dsc::Descriptor> describe_many(const dsc::Method& m, const std::vector<dsc::PointCloud>& clouds,
                                           int threads) {
  if (threads < 1) throw dsc::Error("describe_batch: threads must be at least 1");
  std::vector<dsc::Descriptor> out(clouds.size());
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex mutex;
  auto work = [&] {
    for (std::size_t i; (i = next++) < clouds.size();) {
      try {
        out[i] = m.describe(clouds[i]);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
        next = clouds.size();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads && static_cast<std::size_t>(t) < clouds.size(); ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  return out;
}

std::vector<dsc::PointCloud> to_clouds(const py::iterable& items) {
  std::vector<dsc::PointCloud> clouds;
  for (const auto& item : items) {
    const py::array a = py::array::ensure(item);
    if (!a) throw dsc::Error("describe_batch: every scan must be an (N, 3) or (N, 4) array");
    clouds.push_back(to_cloud(a));
  }
  return clouds;
}

// Frame i of an opened recording, read with the GIL released.
dsc::PointCloud read_frame(const dsc::sources::OpenedSource& o, std::size_t i) {
  if (i >= o.source->size()) throw py::index_error();
  py::gil_scoped_release release;
  return o.source->frame(i);
}

// A method with its Python face: describe -> Descriptor, distance between Descriptors.
struct PyMethod {
  dsc::MethodPtr method;

  dsc::Descriptor describe(const py::array& points, const py::object& labels) const {
    dsc::PointCloud cloud = to_cloud(points);
    if (!labels.is_none()) cloud.labels = to_labels(labels, cloud.size());
    py::gil_scoped_release release;
    return method->describe(cloud);
  }
};

// dsc::LoopClosure with the method that describes its scans.
// The library's loop pipeline, as dsc loop drives it.
struct PyLoopClosure {
  dsc::LoopPipeline pipeline;
  // process() releases the GIL; frames from several threads take turns (the map is sequential).
  std::shared_ptr<std::mutex> mutex = std::make_shared<std::mutex>();
};

dsc::MethodPtr method_of(const py::object& o) {
  if (py::isinstance<dsc::DscMethod>(o)) return std::make_shared<dsc::DscMethod>(o.cast<dsc::DscMethod>());
  if (py::isinstance<PyMethod>(o)) return o.cast<PyMethod>().method;
  throw dsc::Error("expected a dsc.DSC or a dsc.Method (dsc.ScanContext(), dsc.baseline(name), ...)");
}

// LoopClosure.process()'s answer for a frame's best candidate.
py::dict match_dict(const dsc::LoopMatch& match) {
  py::dict out("query"_a = match.query, "match"_a = match.match, "distance"_a = match.distance,
               "reported"_a = match.reported, "yaw"_a = match.yaw);
  if (match.registration) {
    const auto& r = *match.registration;
    out["pose"] = r.pose;
    out["fitness"] = r.fitness;
    out["rmse"] = r.rmse;
    out["accepted"] = r.accepted;
    out["search_score"] = r.search_score;
    out["information"] = r.information;
  }
  return out;
}

py::dict metrics_dict(const dsc::eval::PairMetrics& m) {
  return py::dict("f1_max"_a = m.f1_max, "f1_threshold"_a = m.f1_threshold, "f1_precision"_a = m.f1_precision,
                  "f1_recall"_a = m.f1_recall, "ep"_a = m.ep, "p_r0"_a = m.p_r0, "r_p100"_a = m.r_p100,
                  "average_precision"_a = m.average_precision, "positives"_a = m.positives,
                  "negatives"_a = m.negatives);
}

}  // namespace

PYBIND11_MODULE(dsc, m) {
  m.doc() =
      "dsc: Deep Scan Context LiDAR place recognition.\n\n"
      "DSC(model=None)           the learned descriptor (the shipped model by default)\n"
      "ScanContext(), IntensityScanContext(), M2DP(), LidarIris(), SemanticScanContext(), baseline(name)\n"
      "Database(dim)             exact k-NN place database (add, search with a time exclusion, save/load)\n"
      "LoopClosure(method, ...)  online loop closure over a stream of scans\n"
      "pair_metrics, pr_curve    F1max, EP and the precision-recall curve of scored pairs\n"
      "read_cloud, read_kitti_bin, read_labels, read_pcd, read_poses, read_times, KittiSequence, read_descriptor_file\n"
      "open(path)                any recording dsc reads (KITTI, scan folders, ROS 1/2 bags, MCAP, ...)\n"
      "model_path(), data_dir()  where the shipped model and data are found ($DSC_MODEL, $DSC_DATA)\n\n"
      "Points are (N, 3) or (N, 4) float32/float64 arrays (x, y, z[, intensity]) in the sensor frame.\n"
      "Errors raise dsc.Error (a ValueError) with the library's message.";
  m.attr("__version__") = "0.1.0";

  py::register_exception<dsc::Error>(m, "Error", PyExc_ValueError);

  py::class_<dsc::Descriptor>(m, "Descriptor",
                              "A method's descriptor of one scan: values (rows x cols) and the retrieval key.")
      .def_property_readonly("values", &values_array, "(cols,) or (rows, cols) float32")
      .def_property_readonly("key", [](const dsc::Descriptor& d) { return to_array(d.key); },
                             "the vector the database indexes (float32)")
      .def_readonly("rows", &dsc::Descriptor::rows)
      .def_readonly("cols", &dsc::Descriptor::cols)
      .def("__repr__", [](const dsc::Descriptor& d) {
        return "<dsc.Descriptor " + std::to_string(d.rows) + " x " + std::to_string(d.cols) + ", key " +
               std::to_string(d.key.size()) + ">";
      });

  py::class_<PyMethod>(m, "Method", "A place-recognition method (DSC or a baseline).")
      .def_property_readonly("name", [](const PyMethod& p) { return p.method->name(); })
      .def("describe", &PyMethod::describe, "points"_a, "labels"_a = py::none(),
           "Descriptor of one scan ((N, 3) or (N, 4) float32/float64). labels: (N,) SemanticKITTI labels of the "
           "points (the class is the low 16 bits), which Semantic Scan Context needs and the others ignore. "
           "Releases the GIL.")
      .def(
          "describe_batch",
          [](const PyMethod& p, const py::iterable& scans, int threads) {
            const auto clouds = to_clouds(scans);
            py::gil_scoped_release release;
            return describe_many(*p.method, clouds, threads);
          },
          "scans"_a, "threads"_a = 1, "Descriptors of several scans, described on `threads` threads.")
      .def(
          "similarity", [](const PyMethod& p, const dsc::Descriptor& a, const dsc::Descriptor& b) {
            return p.method->similarity(a, b);
          },
          "a"_a, "b"_a, "The method's similarity of two descriptors (higher = same place).");

  py::class_<dsc::DscMethod>(m, "DSC",
                             "Deep Scan Context. DSC(model=None, yaw_hypotheses=1): model None is the shipped "
                             "model (dsc.model_path()).")
      .def(py::init([](std::optional<std::filesystem::path> model, int yaw_hypotheses) {
             const auto path = model ? *model : dsc::model_path();
             if (!std::filesystem::exists(path))
               throw dsc::file_error(path.string(), "DSC model not found (" + dsc::model_search_description() + ")");
             auto method = dsc::DscMethod::load(path);
             return yaw_hypotheses == 1 ? method : method.with_yaw_hypotheses(yaw_hypotheses);
           }),
           "model"_a = py::none(), "yaw_hypotheses"_a = 1)
      .def_property_readonly("name", &dsc::DscMethod::name)
      .def_property_readonly("dim", [](const dsc::DscMethod& d) { return d.config().output_dim; })
      .def(
          "describe",
          [](const dsc::DscMethod& d, const py::array& points) {
            dsc::Descriptor out;
            if (const dsc::Point* view = point_view(points)) {  // read in place: no copy
              const auto n = static_cast<std::size_t>(points.shape(0));
              py::gil_scoped_release release;
              out = d.describe_points(view, n);
            } else {
              const dsc::PointCloud cloud = to_cloud(points);
              py::gil_scoped_release release;
              out = d.describe(cloud);
            }
            return values_array(out);
          },
          "points"_a,
          "The descriptor of one scan: (256,) float32 of unit length ((n, 256) with n yaw hypotheses). "
          "A C-contiguous (N, 4) float32 array (what dsc.read_kitti_bin returns) is read in place; other "
          "layouts are converted once. Releases the GIL.")
      .def(
          "describe_batch",
          [](const dsc::DscMethod& d, const py::iterable& scans, int threads) {
            const auto clouds = to_clouds(scans);
            std::vector<dsc::Descriptor> out;
            {
              py::gil_scoped_release release;
              out = describe_many(d, clouds, threads);
            }
            const auto dim = static_cast<py::ssize_t>(d.config().output_dim);
            py::array_t<float> a({static_cast<py::ssize_t>(out.size()), dim});
            for (std::size_t i = 0; i < out.size(); ++i)
              std::memcpy(a.mutable_data(static_cast<py::ssize_t>(i)), out[i].key.data(),
                          static_cast<std::size_t>(dim) * sizeof(float));
            return a;
          },
          "scans"_a, "threads"_a = 1, "Keys of several scans as a (B, 256) float32 array.")
      .def(
          "method", [](const dsc::DscMethod& d) { return PyMethod{std::make_shared<dsc::DscMethod>(d)}; },
          "This network as a dsc.Method (Descriptor objects, similarity, LoopClosure).");

  auto baseline = [](const std::string& name) { return PyMethod{dsc::make_baseline(name)}; };
  m.def("baseline", baseline, "name"_a,
        "A baseline by name: 'sc', 'isc', 'm2dp', 'iris' or 'ssc' (describe(points, labels)).");
  m.def("ScanContext", [baseline] { return baseline("sc"); }, "Scan Context (Kim and Kim, IROS 2018).");
  m.def("IntensityScanContext", [baseline] { return baseline("isc"); }, "Intensity Scan Context (ICRA 2020).");
  m.def("M2DP", [baseline] { return baseline("m2dp"); }, "M2DP (He et al., IROS 2016).");
  m.def("LidarIris", [baseline] { return baseline("iris"); }, "LiDAR Iris (Wang et al., IROS 2020).");
  m.def("SemanticScanContext", [baseline] { return baseline("ssc"); },
        "Semantic Scan Context (Li et al., IROS 2021): describe(points, labels) with one SemanticKITTI label "
        "per point.");

  py::class_<dsc::Database>(m, "Database",
                            "Exact k-NN over float32 keys with frame ids, times and persistence.")
      .def(py::init<std::size_t>(), "dim"_a)
      .def_property_readonly("dim", &dsc::Database::dim)
      .def("__len__", &dsc::Database::size)
      .def(
          "add",
          [](dsc::Database& db, const py::array_t<float, py::array::c_style | py::array::forcecast>& key,
             dsc::FrameId frame, double time) { return db.add(key_vector(key), frame, time); },
          "key"_a, "frame"_a, "time"_a = 0.0, "Adds one key; returns its index.")
      .def(
          "search",
          [](const dsc::Database& db, const py::array_t<float, py::array::c_style | py::array::forcecast>& key,
             std::size_t k, double t_query, double exclude_seconds) {
            const auto q = key_vector(key);
            if (q.size() != db.dim())
              throw dsc::Error("search: key has " + std::to_string(q.size()) + " values, the database " +
                               std::to_string(db.dim()));
            std::vector<dsc::Match> found;
            {
              py::gil_scoped_release release;
              found = db.query(q, k, t_query, exclude_seconds);
            }
            py::list out;
            for (const auto& f : found) out.append(py::make_tuple(f.frame, f.distance));
            return out;
          },
          "key"_a, "k"_a = 1, "t_query"_a = kInf, "exclude_seconds"_a = 0.0,
          "The k nearest keys as [(frame, L2 distance)], nearest first, among entries with time <= "
          "t_query - exclude_seconds. Releases the GIL.")
      .def("save", [](const dsc::Database& db, const std::filesystem::path& p) { db.save(p); }, "path"_a,
           "Writes the database atomically.")
      .def_static("load", [](const std::filesystem::path& p) { return dsc::Database::load(p); }, "path"_a);

  py::class_<PyLoopClosure>(m, "LoopClosure",
                            "Online loop closure: each scan queries the frames older than exclude_seconds, "
                            "then joins the map.")
      .def(py::init([](const py::object& method, double exclude_seconds, std::optional<double> threshold,
                       double positive_distance, bool verify, int verify_candidates,
                       std::optional<Eigen::Matrix4d> lidar_to_pose, int track_frames, double consistency_seconds,
                       bool track_prediction, int threads) {
             dsc::LoopClosureConfig c;
             if (threads < 1 || threads > 1024) throw dsc::Error("LoopClosure: threads must be in 1..1024");
             if (lidar_to_pose) c.lidar_to_pose = *lidar_to_pose;
             if (track_frames < 0) throw dsc::Error("LoopClosure: track_frames must be >= 0");
             c.track_frames = track_frames;
             if (!(consistency_seconds >= 0.0)) throw dsc::Error("LoopClosure: consistency_seconds must be >= 0");
             c.consistency_seconds = consistency_seconds;
             c.track_prediction = track_prediction;
             c.exclude_seconds = exclude_seconds;
             c.positive_distance_m = positive_distance;
             c.verify = verify;
             c.verify_candidates = verify_candidates;
             if (verify && !dsc::registration_available())
               throw dsc::Error("LoopClosure: verify needs Open3D, and this dsc was built without it");
             auto mp = method_of(method);
             // As `dsc loop`: no threshold by default (verifying: the best verify_candidates of
             // every frame are verified; otherwise every frame's best match is reported).
             c.threshold = threshold.value_or(kInf);
             return PyLoopClosure{dsc::LoopPipeline(mp, dsc::LoopPipelineConfig{c, threads})};
           }),
           "method"_a, "exclude_seconds"_a = 30.0, "threshold"_a = py::none(), "positive_distance"_a = 3.0,
           "verify"_a = false, "verify_candidates"_a = 3, "lidar_to_pose"_a = py::none(),
           "track_frames"_a = dsc::LoopClosureConfig{}.track_frames,
           "consistency_seconds"_a = dsc::LoopClosureConfig{}.consistency_seconds,
           "track_prediction"_a = dsc::LoopClosureConfig{}.track_prediction,
           "threads"_a = dsc::LoopPipelineConfig{}.threads,
           "method: dsc.DSC() or a dsc.Method; threshold: distances up to it are reported or, with verify, "
           "verified (None: no bound, as dsc loop); positive_distance (m): without verify a match this close to "
           "the query's pose counts as correct, and frames with an older frame this close are the revisits of "
           "the recall; verify: report a match only when verifying the two scans (an initial pose search over "
           "every yaw, Open3D point-to-plane ICP) accepts it, trying the best verify_candidates; a verified "
           "loop counts as correct when its pose is within 0.5 m and 2 degrees of the truth; lidar_to_pose: the "
           "calibration of the camera_pose given to process() (a KITTI sequence's Tr; None: they are LiDAR "
           "poses); track_frames: after a loop, its match's map neighbours are verified first for this many "
           "frames (dsc loop --track-frames); consistency_seconds: an accepted registration that disagrees, through "
           "the odometry given to process(), with at least 2 more of the loops of the last this many seconds than "
           "it agrees with is dropped (dsc loop --consistency-seconds; 0: off); track_prediction: a tracked "
           "candidate is registered first from the pose the last loop predicts through the odometry (dsc loop "
           "--no-track-prediction turns it off); threads: run()'s describe workers (dsc loop --threads).")
      .def_property_readonly(
          "threshold", [](const PyLoopClosure& lc) { return lc.pipeline.closure().config().threshold; },
          "The distance bound in use (inf: none).")
      .def(
          "process",
          [](PyLoopClosure& lc, const py::array& points, dsc::FrameId frame, double time,
             std::optional<Eigen::Matrix4d> camera_pose, std::optional<Eigen::Matrix4d> odometry) -> py::object {
            dsc::PointCloud cloud = to_cloud(points);
            std::optional<dsc::LoopMatch> match;
            {
              py::gil_scoped_release release;
              const std::lock_guard<std::mutex> lock(*lc.mutex);
              match = lc.pipeline.process(cloud, frame, time, camera_pose, odometry).match;
            }
            if (!match) return py::none();
            return py::object(match_dict(*match));
          },
          "points"_a, "frame"_a, "time"_a, "camera_pose"_a = py::none(), "odometry"_a = py::none(),
          "Describes the scan, looks it up among frames older than exclude_seconds, adds it. Returns the best "
          "match as a dict (query, match, distance, reported, yaw; with verify also pose: the query scan in the "
          "match scan's frame, fitness, rmse, accepted, information: its 6x6 information, x y z then rotation) or None when there is no candidate yet. "
          "camera_pose: the KITTI camera-0 pose (4x4), for the summary's correctness; odometry: the scan's LiDAR "
          "pose (4x4) from the odometry, for the loops' pairwise consistency check (None: not checked).")
      .def(
          "run",
          [](PyLoopClosure& lc, const dsc::io::KittiSequence& seq, const py::object& progress) {
            // As dsc loop --input: ids the folder's frame numbers, the recording's camera poses as
            // the ground truth and their LiDAR poses Tr^-1 P Tr as the odometry.
            const dsc::Trajectory& traj = seq.trajectory();
            std::vector<std::size_t> numbers(seq.size());
            for (std::size_t i = 0; i < seq.size(); ++i) numbers[i] = seq.frame_index(i);
            dsc::StreamOptions so;
            so.original_index = &numbers;
            const bool poses = traj.size() >= seq.size() && seq.size() > 0;
            if (poses) so.truth = &traj.camera_poses;
            std::vector<dsc::StreamedFrame> plan = dsc::stream_plan(seq, so);
            if (poses)
              for (auto& f : plan) f.odometry = traj.lidar_pose(f.source_index);
            std::vector<dsc::LoopMatch> matches;
            dsc::ProgressFn report;
            if (!progress.is_none())
              report = [&](std::size_t done, std::size_t total, const std::string&) {
                const py::gil_scoped_acquire gil;  // run() reports on this thread
                progress(done, total);
              };
            {
              py::gil_scoped_release release;
              const std::lock_guard<std::mutex> lock(*lc.mutex);
              lc.pipeline.run(
                  seq, plan, [&](const dsc::LoopFrame& f) {
                    if (f.match) matches.push_back(*f.match);
                  },
                  report);
            }
            py::list out;
            for (const auto& m : matches) out.append(match_dict(m));
            return out;
          },
          "sequence"_a, "progress"_a = py::none(),
          "Streams a dsc.KittiSequence as dsc loop --input does: describe and scan preparation on `threads` "
          "worker threads, each frame through the map in order, the recording's poses as the ground truth and "
          "the odometry. Returns process()'s dict for every frame that had a candidate, in order. progress: "
          "called as progress(frames done, frames) every 4 frames a thread and at the end.")
      .def(
          "summary",
          [](const PyLoopClosure& lc) {
            const std::lock_guard<std::mutex> lock(*lc.mutex);
            const auto s = lc.pipeline.closure().summary();
            return py::dict("frames"_a = s.frames, "revisits"_a = s.revisits, "reported"_a = s.reported,
                            "correct"_a = s.correct, "wrong"_a = s.wrong(), "precision"_a = s.precision(),
                            "recall"_a = s.recall(), "best_f1"_a = s.best_f1, "best_threshold"_a = s.best_threshold);
          },
          "Precision and recall of the reported matches over the frames given a pose (with verify: a loop is "
          "correct when its pose is within 0.5 m and 2 degrees of the truth; recall over the frames with an "
          "older frame within positive_distance).");

  m.def(
      "pair_metrics",
      [](const std::vector<double>& scores, const std::vector<int>& labels) {
        if (scores.size() != labels.size())
          throw dsc::Error("pair_metrics: " + std::to_string(scores.size()) + " scores but " +
                           std::to_string(labels.size()) + " labels");
        return metrics_dict(dsc::eval::pair_metrics(scores, labels));
      },
      "scores"_a, "labels"_a,
      "F1max (and its threshold), EP, average precision of pair scores (higher = same place) and 0/1 labels.");
  m.def(
      "pr_curve",
      [](const std::vector<double>& scores, const std::vector<int>& labels) {
        if (scores.size() != labels.size()) throw dsc::Error("pr_curve: scores and labels differ in length");
        const auto c = dsc::eval::precision_recall_curve(scores, labels);
        return py::make_tuple(py::array_t<double>(c.precision.size(), c.precision.data()),
                              py::array_t<double>(c.recall.size(), c.recall.data()),
                              py::array_t<double>(c.thresholds.size(), c.thresholds.data()));
      },
      "scores"_a, "labels"_a,
      "(precision, recall, thresholds) of score >= threshold in scikit-learn's layout: thresholds ascend, and "
      "precision / recall have one entry more, the sentinel (1, 0).");

  m.def("read_cloud", [](const std::filesystem::path& p) { return cloud_array(dsc::io::read_cloud(p)); }, "path"_a,
        "A scan file by its extension (.bin KITTI, .pcd, ...) as an (N, 4) float32 array.");
  m.def("read_kitti_bin", [](const std::filesystem::path& p) { return cloud_array(dsc::io::read_kitti_bin(p)); },
        "path"_a, "A KITTI velodyne .bin file as an (N, 4) float32 array.");
  m.def(
      "read_labels",
      [](const std::filesystem::path& p) {
        const auto v = dsc::io::read_labels(p);
        py::array_t<std::uint32_t> out(static_cast<py::ssize_t>(v.size()));
        if (!v.empty()) std::memcpy(out.mutable_data(), v.data(), v.size() * sizeof(std::uint32_t));
        return out;
      },
      "path"_a, "A SemanticKITTI .label file as an (N,) uint32 array (class in the low 16 bits, instance above).");
  m.def("read_pcd", [](const std::filesystem::path& p) { return cloud_array(dsc::io::read_pcd(p)); }, "path"_a,
        "A PCD file (ASCII or binary) as an (N, 4) float32 array.");
  m.def("read_poses", &dsc::io::read_poses, "path"_a, "KITTI poses.txt as a list of 4x4 arrays.");
  m.def("read_times", &dsc::io::read_times, "path"_a, "KITTI times.txt (seconds).");
  m.def(
      "read_descriptor_file",
      [](const std::filesystem::path& p) {
        const auto f = dsc::io::read_descriptor_file(p);
        py::array_t<float> v({static_cast<py::ssize_t>(f.size()), static_cast<py::ssize_t>(f.rows),
                              static_cast<py::ssize_t>(f.cols)});
        if (!f.values.empty()) std::memcpy(v.mutable_data(), f.values.data(), f.values.size() * sizeof(float));
        return py::make_tuple(f.method, f.frames, v);
      },
      "path"_a, "What `dsc describe` writes: (method, frames, values of shape (frames, rows, cols)).");

  py::class_<dsc::io::KittiSequence>(m, "KittiSequence", "A KITTI-layout folder (velodyne/*.bin, poses, times).")
      .def(py::init([](const std::filesystem::path& dir, bool allow_sparse) {
             dsc::io::KittiSequenceOptions o;
             o.allow_sparse = allow_sparse;
             return std::make_unique<dsc::io::KittiSequence>(dir, o);
           }),
           "dir"_a, "allow_sparse"_a = false)
      .def_property_readonly("name", &dsc::io::KittiSequence::name)
      .def("__len__", &dsc::io::KittiSequence::size)
      .def("__getitem__", [](const dsc::io::KittiSequence& s, std::size_t i) {
             if (i >= s.size()) throw py::index_error();
             return cloud_array(s.frame(i));
           })
      .def("labels", [](const dsc::io::KittiSequence& s, std::size_t i) {
             if (i >= s.size()) throw py::index_error();
             return labels_array(s.frame(i));
           }, "i"_a, "The (N,) uint16 SemanticKITTI classes of the i-th scan's points (labels/*.label), or None.")
      .def("frame_index", &dsc::io::KittiSequence::frame_index, "i"_a, "The frame number of the i-th scan.")
      .def_property_readonly("times", [](const dsc::io::KittiSequence& s) { return s.trajectory().times; })
      .def_property_readonly("camera_poses", [](const dsc::io::KittiSequence& s) { return s.trajectory().camera_poses; },
                             "KITTI camera-0 poses (4x4) of the scans, when poses.txt is there")
      .def("lidar_pose", [](const dsc::io::KittiSequence& s, std::size_t i) { return s.trajectory().lidar_pose(i); },
           "i"_a, "The 4x4 LiDAR pose of the i-th scan.")
      .def_property_readonly("Tr", [](const dsc::io::KittiSequence& s) { return s.trajectory().Tr; },
                             "calib.txt's Tr (4x4, LiDAR -> camera 0; the identity without one)");

  py::class_<dsc::sources::OpenedSource>(
      m, "Sequence",
      "A recording opened by dsc.open(path): KITTI folders, folders of .bin/.pcd/.ply scans, ROS 1 bags, ROS 2 "
      ".db3, MCAP, MulRan, NCLT (what `dsc describe --input` reads).")
      .def_property_readonly("name", [](const dsc::sources::OpenedSource& o) { return o.source->name(); })
      .def_property_readonly("kind", [](const dsc::sources::OpenedSource& o) { return o.info.kind; })
      .def("__len__", [](const dsc::sources::OpenedSource& o) { return o.source->size(); })
      .def("__getitem__", [](const dsc::sources::OpenedSource& o, std::size_t i) { return cloud_array(read_frame(o, i)); })
      .def("labels", [](const dsc::sources::OpenedSource& o, std::size_t i) { return labels_array(read_frame(o, i)); },
           "i"_a, "The (N,) uint16 SemanticKITTI classes of frame i's points, or None where it has none.")
      .def_property_readonly("times", [](const dsc::sources::OpenedSource& o) { return o.source->trajectory().times; })
      .def_property_readonly("camera_poses",
                             [](const dsc::sources::OpenedSource& o) { return o.source->trajectory().camera_poses; },
                             "KITTI camera-0 poses (4x4) of the frames, where the recording has ground truth")
      .def("lidar_pose", [](const dsc::sources::OpenedSource& o, std::size_t i) { return o.source->lidar_pose(i); },
           "i"_a, "The 4x4 LiDAR pose of frame i.")
      .def_property_readonly("Tr", [](const dsc::sources::OpenedSource& o) { return o.source->trajectory().Tr; },
                             "the recording's LiDAR -> camera-0 calibration (4x4; the identity without one)");
  m.def(
      "open",
      [](const std::filesystem::path& path, const std::string& format, const std::string& topic, bool allow_sparse) {
        dsc::sources::InputOptions o;
        o.format = format;
        o.topic = topic;
        o.allow_sparse = allow_sparse;
        return dsc::sources::open_input(path, o);
      },
      "path"_a, "format"_a = "", "topic"_a = "", "allow_sparse"_a = false,
      "Opens a recording as a dsc.Sequence. format: '' detects it (dsc.input_formats() lists the kinds); "
      "topic: the PointCloud2 topic of a bag ('' = its only one).");
  m.def("input_formats", &dsc::sources::input_formats, "The recording kinds dsc.open knows.");

  m.def(
      "_describe_seconds",
      [](const dsc::DscMethod& d, const py::array& points, int repeats) {
        const dsc::PointCloud cloud = to_cloud(points);
        py::gil_scoped_release release;
        std::vector<double> t;
        for (int r = 0; r < repeats; ++r) {
          const auto t0 = std::chrono::steady_clock::now();
          const auto out = d.describe(cloud);
          t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
          if (out.values.empty()) throw dsc::Error("empty descriptor");
        }
        return t;
      },
      "net"_a, "points"_a, "repeats"_a,
      "Benchmark helper: seconds of each of `repeats` C++ describe() calls on one converted cloud (no Python "
      "in the loop), to measure the binding's overhead (bench/python_describe.py).");

  m.def("registration_available", &dsc::registration_available,
        "Whether this build verifies loops by registration (Open3D): LoopClosure(..., verify=True).");
  m.def("model_path", &dsc::model_path, "name"_a = "dsc-default.dscm",
        "The shipped model file: $DSC_MODEL, else share/dsc/models of the install prefix.");
  m.def("data_dir", &dsc::data_dir, "The data folder: $DSC_DATA, else share/dsc/data of the install prefix.");
}
