#include "dsc/sim/raycaster.hpp"

#include <embree3/rtcore.h>

#include <Eigen/Geometry>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <future>
#include <map>
#include <mutex>
#include <string>

#if defined(__SSE__) || defined(__x86_64__)
#include <xmmintrin.h>
#define DSC_SIM_HAVE_MXCSR 1
#endif

#include "dsc/error.hpp"
#include "dsc/sim/labels.hpp"
#include "hash.hpp"
#include "sensor_model.hpp"

namespace dsc::sim {

namespace {

constexpr int kPacket = 16;

// Flush-to-zero / denormals-are-zero for the ray thread (Embree's advice), restored on exit so
// callers' numerics are untouched.
struct FtzGuard {
#ifdef DSC_SIM_HAVE_MXCSR
  unsigned int saved = _mm_getcsr();
  FtzGuard() { _mm_setcsr(saved | 0x8040u); }
  ~FtzGuard() { _mm_setcsr(saved); }
#endif
};

void check_device(RTCDevice device, const char* what) {
  const RTCError e = rtcGetDeviceError(device);
  if (e != RTC_ERROR_NONE)
    throw Error(std::string("simulator: Embree error ") + std::to_string(static_cast<int>(e)) + " in " + what,
                Error::Kind::Internal);
}

// Triangle soup being assembled (float vertices relative to some origin).
struct Mesh {
  std::vector<float> v;          // x y z ...
  std::vector<std::uint32_t> i;  // a b c ...
  std::vector<Material> material;

  std::uint32_t vertex(const Eigen::Vector3d& p) {
    v.push_back(static_cast<float>(p.x()));
    v.push_back(static_cast<float>(p.y()));
    v.push_back(static_cast<float>(p.z()));
    return static_cast<std::uint32_t>(v.size() / 3 - 1);
  }
  void tri(std::uint32_t a, std::uint32_t b, std::uint32_t c, Material m) {
    i.insert(i.end(), {a, b, c});
    material.push_back(m);
  }
  // A box; `to_local` maps world points into the mesh's frame.
  template <typename F>
  void box(const Box& b, const F& to_local) {
    const double c = std::cos(b.yaw), s = std::sin(b.yaw);
    std::uint32_t idx[8];
    for (int k = 0; k < 8; ++k) {
      const double x = (k & 1 ? 1 : -1) * static_cast<double>(b.half.x());
      const double y = (k & 2 ? 1 : -1) * static_cast<double>(b.half.y());
      const double z = (k & 4 ? 1 : -1) * static_cast<double>(b.half.z());
      idx[k] = vertex(to_local(b.center + Eigen::Vector3d(c * x - s * y, s * x + c * y, z)));
    }
    static constexpr int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& f : faces) {
      tri(idx[f[0]], idx[f[1]], idx[f[2]], b.material);
      tri(idx[f[0]], idx[f[2]], idx[f[3]], b.material);
    }
  }

  // Attach as a triangle geometry of `scene` with id `id`.
  void attach(RTCDevice device, RTCScene scene, unsigned id) const {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    // rtcSetNewGeometryBuffer pads the buffer (Embree reads 16 bytes past the last vertex).
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), v.size() / 3));
    auto* ib = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                   3 * sizeof(std::uint32_t), i.size() / 3));
    if (!vb || !ib) {
      rtcReleaseGeometry(g);
      check_device(device, "rtcSetNewGeometryBuffer");
      throw Error("simulator: Embree could not allocate a geometry buffer", Error::Kind::Internal);
    }
    std::copy(v.begin(), v.end(), vb);
    std::copy(i.begin(), i.end(), ib);
    rtcSetGeometryMask(g, 0xFFFFFFFFu);
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(scene, g, id);
    rtcReleaseGeometry(g);
  }
};

// One tile: its committed BVH (geometry 0 triangles, 1 spheres) and per-primitive materials.
struct TileScene {
  RTCScene scene = nullptr;
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  std::vector<Material> tri_material;
  std::vector<DynamicSlot> slots;
  ~TileScene() {
    if (scene) rtcReleaseScene(scene);
  }
};

constexpr unsigned kTriGeom = 0, kSphereGeom = 1;

// Yaw of the pose, tilt of the road under it (slopes over +-2 m along the car's axes).
Eigen::Matrix3d sensor_rotation(const RoadNetwork& roads, const Eigen::Matrix4d& pose) {
  const double yaw = std::atan2(pose(1, 0), pose(0, 0));
  const Eigen::Vector2d p = pose.topRightCorner<2, 1>();
  const Eigen::Vector2d f(std::cos(yaw), std::sin(yaw)), l(-std::sin(yaw), std::cos(yaw));
  constexpr double h = 2.0;
  const double df = (roads.height(p + h * f) - roads.height(p - h * f)) / (2 * h);
  const double dl = (roads.height(p + h * l) - roads.height(p - h * l)) / (2 * h);
  const Eigen::Vector3d x = Eigen::Vector3d(f.x(), f.y(), df).normalized();
  const Eigen::Vector3d y0 = Eigen::Vector3d(l.x(), l.y(), dl).normalized();
  const Eigen::Vector3d z = x.cross(y0).normalized();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R;
}

std::shared_ptr<const TileScene> build_tile(RTCDevice device, const TileContent& c) {
  auto tile = std::make_shared<TileScene>();
  tile->origin = c.origin;
  tile->slots = c.slots;
  const Eigen::Vector3d o(c.origin.x(), c.origin.y(), 0.0);
  auto to_local = [&](const Eigen::Vector3d& p) { return Eigen::Vector3d(p - o); };

  Mesh mesh;
  const auto& hf = c.terrain;
  for (int y = 0; y < hf.ny; ++y)
    for (int x = 0; x < hf.nx; ++x)
      mesh.vertex(Eigen::Vector3d(hf.origin.x() + hf.step * x - o.x(), hf.origin.y() + hf.step * y - o.y(),
                                  hf.z[static_cast<std::size_t>(y * hf.nx + x)]));
  for (int y = 0; y + 1 < hf.ny; ++y)
    for (int x = 0; x + 1 < hf.nx; ++x) {
      const auto a = static_cast<std::uint32_t>(y * hf.nx + x), b = a + 1;
      const auto d = static_cast<std::uint32_t>(a + static_cast<std::uint32_t>(hf.nx)), e = d + 1;
      const Material m = hf.cell_material[static_cast<std::size_t>(y * (hf.nx - 1) + x)];
      mesh.tri(a, b, e, m);
      mesh.tri(a, e, d, m);
    }
  for (const auto& b : c.boxes) mesh.box(b, to_local);

  tile->scene = rtcNewScene(device);
  rtcSetSceneBuildQuality(tile->scene, RTC_BUILD_QUALITY_HIGH);  // built once, traced often
  mesh.attach(device, tile->scene, kTriGeom);
  if (!c.spheres.empty()) {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4,
                                                           4 * sizeof(float), c.spheres.size()));
    if (!vb) {
      rtcReleaseGeometry(g);
      throw Error("simulator: Embree could not allocate the sphere buffer", Error::Kind::Internal);
    }
    for (std::size_t k = 0; k < c.spheres.size(); ++k) {
      const Eigen::Vector3d p = to_local(c.spheres[k].center);
      vb[4 * k + 0] = static_cast<float>(p.x());
      vb[4 * k + 1] = static_cast<float>(p.y());
      vb[4 * k + 2] = static_cast<float>(p.z());
      vb[4 * k + 3] = c.spheres[k].radius;
    }
    rtcSetGeometryMask(g, 0xFFFFFFFFu);
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(tile->scene, g, kSphereGeom);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(tile->scene);
  check_device(device, "tile commit");
  tile->tri_material = std::move(mesh.material);
  return tile;
}

}  // namespace

struct Raycaster::Impl {
  std::shared_ptr<const World> world;
  SensorConfig sensor;
  RTCDevice device = nullptr;
  std::vector<float> dir;        // unit ray directions, beam-major: (beam * steps + az) * 3
  std::vector<int> traced_beams;  // beams with at least one ray not hidden by the ego car
  std::vector<std::uint8_t> blocked;  // per ray: hidden by the ego car (never traced)
  std::array<float, static_cast<std::size_t>(Material::Count)> reflectivity = detail::reflectivity_table();

  mutable std::mutex mu;
  struct Entry {
    std::shared_future<std::shared_ptr<const TileScene>> tile;
    std::uint64_t last_use = 0;
  };
  mutable std::map<std::pair<int, int>, Entry> cache;
  mutable std::uint64_t clock = 0;
  mutable std::atomic<std::size_t> built{0}, requests{0};
  mutable std::atomic<std::int64_t> build_ns{0};

  std::shared_ptr<const TileScene> tile(int ix, int iy) const {
    ++requests;
    std::shared_future<std::shared_ptr<const TileScene>> fut;
    std::promise<std::shared_ptr<const TileScene>> promise;
    bool build = false;
    {
      std::lock_guard<std::mutex> lock(mu);
      auto it = cache.find({ix, iy});
      if (it != cache.end()) {
        it->second.last_use = ++clock;
        fut = it->second.tile;
      } else {
        fut = promise.get_future().share();
        cache[{ix, iy}] = Entry{fut, ++clock};
        build = true;
        // Evict the least recently used finished tiles (users keep theirs alive by shared_ptr).
        while (cache.size() > std::max<std::size_t>(world->config().tile_cache, 1)) {
          auto victim = cache.end();
          for (auto e = cache.begin(); e != cache.end(); ++e) {
            if (e->first == std::make_pair(ix, iy)) continue;
            if (e->second.tile.wait_for(std::chrono::seconds(0)) != std::future_status::ready) continue;
            if (victim == cache.end() || e->second.last_use < victim->second.last_use) victim = e;
          }
          if (victim == cache.end()) break;
          cache.erase(victim);
        }
      }
    }
    if (build) {
      const auto t0 = std::chrono::steady_clock::now();
      try {
        promise.set_value(build_tile(device, world->tile(ix, iy)));
      } catch (...) {
        promise.set_exception(std::current_exception());
        std::lock_guard<std::mutex> lock(mu);
        cache.erase({ix, iy});
      }
      build_ns += std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count();
      ++built;
    }
    return fut.get();
  }
};

Raycaster::Raycaster(std::shared_ptr<const World> world, SensorConfig sensor) : impl_(std::make_unique<Impl>()) {
  if (!world) throw Error("simulator: no world", Error::Kind::Internal);
  if (sensor.elevations_deg.empty() || sensor.elevations_deg.size() > 255 || sensor.azimuth_steps < 1)
    throw Error("simulator: sensor '" + sensor.name + "' needs 1..255 beams and >= 1 azimuth step");
  impl_->world = std::move(world);
  impl_->sensor = std::move(sensor);
  impl_->device = rtcNewDevice(nullptr);
  if (!impl_->device) throw Error("simulator: rtcNewDevice failed", Error::Kind::Internal);
  const auto& s = impl_->sensor;
  const int steps = s.azimuth_steps;
  impl_->dir.resize(static_cast<std::size_t>(s.beams() * steps * 3));
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  for (int b = 0; b < s.beams(); ++b) {
    const double e = s.elevations_deg[static_cast<std::size_t>(b)] * kDeg;
    bool any = false;
    for (int a = 0; a < steps; ++a) {
      // Azimuth from -180 deg (behind) counter-clockwise; x forward, y left, z up.
      const double az = -3.14159265358979323846 + 2.0 * 3.14159265358979323846 * (a + 0.5) / steps;
      float* d = &impl_->dir[static_cast<std::size_t>((b * steps + a) * 3)];
      d[0] = static_cast<float>(std::cos(e) * std::cos(az));
      d[1] = static_cast<float>(std::cos(e) * std::sin(az));
      d[2] = static_cast<float>(std::sin(e));
      const bool hidden = s.ego_blocked(e, az);
      impl_->blocked.push_back(hidden ? 1 : 0);
      any = any || !hidden;
    }
    if (any) impl_->traced_beams.push_back(b);
  }
}

Raycaster::~Raycaster() {
  if (impl_) {
    impl_->cache.clear();
    if (impl_->device) rtcReleaseDevice(impl_->device);
  }
}

const SensorConfig& Raycaster::sensor() const noexcept { return impl_->sensor; }
const World& Raycaster::world() const noexcept { return *impl_->world; }

RaycasterStats Raycaster::stats() const {
  RaycasterStats st;
  st.tiles_built = impl_->built;
  st.tile_requests = impl_->requests;
  st.tile_build_seconds = static_cast<double>(impl_->build_ns.load()) * 1e-9;
  std::lock_guard<std::mutex> lock(impl_->mu);
  st.tiles_cached = impl_->cache.size();
  return st;
}

Eigen::Matrix4d Raycaster::sensor_pose(const Eigen::Matrix4d& pose) const {
  const World& W = *impl_->world;
  Eigen::Matrix4d out = Eigen::Matrix4d::Identity();
  out.topLeftCorner<3, 3>() = sensor_rotation(W.roads(), pose);
  out.topRightCorner<2, 1>() = pose.topRightCorner<2, 1>();
  out(2, 3) = W.roads().height(pose.topRightCorner<2, 1>()) + W.config().sensor_height;
  return out;
}

RenderedScan Raycaster::render(const Eigen::Matrix4d& pose, double time, std::uint64_t noise_seed) const {
  const FtzGuard ftz;
  const Impl& I = *impl_;
  const SensorConfig& S = I.sensor;
  const World& W = *I.world;
  // The sensor rides on the world's (pass-averaged) road: pose z, pitch and roll are replaced by
  // the road's (see RoadNetwork::height), only x, y and yaw of the pose are used.
  const Eigen::Matrix4d at = sensor_pose(pose);
  const Eigen::Matrix3d R = at.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = at.topRightCorner<3, 1>();
  const Eigen::Matrix3d Rt = R.transpose();
  const Eigen::Vector2d p2 = t.head<2>();
  const double radius = S.max_range + W.config().tile_margin;

  // Tiles around the sensor, instanced with the world -> sensor transform.
  std::vector<std::shared_ptr<const TileScene>> tiles;
  for (const auto& [ix, iy] : W.tiles_near(p2, radius)) tiles.push_back(I.tile(ix, iy));

  RTCScene top = rtcNewScene(I.device);
  rtcSetSceneBuildQuality(top, RTC_BUILD_QUALITY_LOW);
  struct SceneGuard {
    RTCScene s;
    ~SceneGuard() { rtcReleaseScene(s); }
  } guard{top};
  for (std::size_t k = 0; k < tiles.size(); ++k) {
    const Eigen::Vector3d o(tiles[k]->origin.x(), tiles[k]->origin.y(), 0.0);
    const Eigen::Vector3d b = Rt * (o - t);
    float xfm[12];
    for (int col = 0; col < 3; ++col)
      for (int row = 0; row < 3; ++row) xfm[col * 3 + row] = static_cast<float>(Rt(row, col));
    for (int row = 0; row < 3; ++row) xfm[9 + row] = static_cast<float>(b(row));
    RTCGeometry inst = rtcNewGeometry(I.device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst, tiles[k]->scene);
    rtcSetGeometryTimeStepCount(inst, 1);
    rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
    rtcSetGeometryMask(inst, 0xFFFFFFFFu);
    rtcCommitGeometry(inst);
    rtcAttachGeometryByID(top, inst, static_cast<unsigned>(k));
    rtcReleaseGeometry(inst);
  }
  // Time-dependent objects directly in the sensor frame.
  std::vector<Box> dyn;
  const double keep_clear = 1.5;
  for (const auto& tile : tiles) W.dynamic_boxes(tile->slots, time, p2, radius, keep_clear, &dyn);
  W.moving_vehicles(p2, radius, time, keep_clear, &dyn);
  Mesh dyn_mesh;
  const auto dyn_id = static_cast<unsigned>(tiles.size());
  if (!dyn.empty()) {
    auto to_sensor = [&](const Eigen::Vector3d& p) { return Eigen::Vector3d(Rt * (p - t)); };
    for (const auto& b : dyn) dyn_mesh.box(b, to_sensor);
    dyn_mesh.attach(I.device, top, dyn_id);
  }
  rtcCommitScene(top);
  check_device(I.device, "frame commit");

  // Trace: one packet = 16 neighbouring azimuths of one beam.
  const int steps = S.azimuth_steps;
  const int beams = S.beams();
  std::vector<detail::RayHit> hits(static_cast<std::size_t>(beams * steps));
  std::vector<std::uint8_t> hit_ok(hits.size(), 0);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  float Rtf[9];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Rtf[r * 3 + c] = static_cast<float>(Rt(r, c));
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[kPacket];
  for (int b : I.traced_beams) {
    for (int a0 = 0; a0 < steps; a0 += kPacket) {
      for (int l = 0; l < kPacket; ++l) {
        const int a = a0 + l;
        valid[l] = a < steps && !I.blocked[static_cast<std::size_t>(b * steps + a)] ? -1 : 0;
        const float* d = &I.dir[static_cast<std::size_t>((b * steps + std::min(a, steps - 1)) * 3)];
        rh.ray.org_x[l] = 0.f;
        rh.ray.org_y[l] = 0.f;
        rh.ray.org_z[l] = 0.f;
        rh.ray.dir_x[l] = d[0];
        rh.ray.dir_y[l] = d[1];
        rh.ray.dir_z[l] = d[2];
        rh.ray.tnear[l] = 0.05f;
        rh.ray.tfar[l] = S.max_range;
        rh.ray.time[l] = 0.f;
        rh.ray.mask[l] = 0xFFFFFFFFu;
        rh.ray.id[l] = static_cast<unsigned>(l);
        rh.ray.flags[l] = 0;
        rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][l] = RTC_INVALID_GEOMETRY_ID;
      }
      bool any = false;
      for (int l = 0; l < kPacket; ++l) any = any || valid[l];
      if (!any) continue;
      rtcIntersect16(valid, top, &ctx, &rh);
      for (int l = 0; l < kPacket && a0 + l < steps; ++l) {
        if (!valid[l] || rh.hit.geomID[l] == RTC_INVALID_GEOMETRY_ID) continue;
        const std::size_t idx = static_cast<std::size_t>(b * steps + a0 + l);
        detail::RayHit& h = hits[idx];
        h.t = rh.ray.tfar[l];
        float nx = rh.hit.Ng_x[l], ny = rh.hit.Ng_y[l], nz = rh.hit.Ng_z[l];
        const unsigned inst = rh.hit.instID[0][l];
        if (inst != RTC_INVALID_GEOMETRY_ID && inst < tiles.size()) {
          // Tile objects are axis-aligned with the world: rotate the normal into the sensor frame.
          const float wx = nx, wy = ny, wz = nz;
          nx = Rtf[0] * wx + Rtf[1] * wy + Rtf[2] * wz;
          ny = Rtf[3] * wx + Rtf[4] * wy + Rtf[5] * wz;
          nz = Rtf[6] * wx + Rtf[7] * wy + Rtf[8] * wz;
          const auto& tile = *tiles[inst];
          h.material = rh.hit.geomID[l] == kTriGeom ? tile.tri_material[rh.hit.primID[l]] : Material::Vegetation;
          h.dynamic = false;
        } else {
          h.material = dyn_mesh.material[rh.hit.primID[l]];
          h.dynamic = true;
        }
        const float nn2 = nx * nx + ny * ny + nz * nz;
        const float dot = nx * rh.ray.dir_x[l] + ny * rh.ray.dir_y[l] + nz * rh.ray.dir_z[l];
        h.cos_inc = nn2 > 0 ? std::abs(dot) / std::sqrt(nn2) : 1.f;
        hit_ok[idx] = 1;
      }
    }
  }

  // Sensor model, in firing order (azimuth columns, beams within a column).
  RenderedScan out;
  out.cloud.points.reserve(hits.size());
  out.cloud.labels.reserve(hits.size());
  out.ring.reserve(hits.size());
  out.material.reserve(hits.size());
  out.dynamic.reserve(hits.size());
  detail::Rng rng(noise_seed);
  for (int a = 0; a < steps; ++a)
    for (int b = 0; b < beams; ++b) {
      const std::size_t idx = static_cast<std::size_t>(b * steps + a);
      if (!hit_ok[idx]) continue;
      float r = 0.f, inten = 0.f;
      if (!detail::sensor_return(S, I.reflectivity.data(), hits[idx], rng, &r, &inten)) continue;
      const float* d = &I.dir[idx * 3];
      const Point p{d[0] * r, d[1] * r, d[2] * r, inten};
      if (p.x > S.ego_box_min[0] && p.x < S.ego_box_max[0] && p.y > S.ego_box_min[1] && p.y < S.ego_box_max[1] &&
          p.z > S.ego_box_min[2] && p.z < S.ego_box_max[2])
        continue;
      out.cloud.points.push_back(p);
      out.cloud.labels.push_back(semantic_label(hits[idx].material));
      out.ring.push_back(static_cast<std::uint8_t>(b));
      out.material.push_back(hits[idx].material);
      out.dynamic.push_back(hits[idx].dynamic ? 1 : 0);
    }
  return out;
}

}  // namespace dsc::sim
