// Runtime latency of the pipeline's steps on this CPU, measured on rendered frames of a world:
// BEV warp, costmap (model::Costmapper, the costmap nodelet's step: tiling + one batched TorchScript
// forward, or the dense forward), planner (31 arcs with terrain and laser points; again with a
// 20000-point cloud, as a 3D lidar projected to 2D gives, beside it), and their sum
// (camera to cmd_vel, without ROS transport: the nodelets share pointers). Prints medians and rates
// against the targets (costmap >= 15 Hz, planner >= 40 Hz).
//
//   runtime_bench MODEL.pt FRAMES.bin N [threads] [tune_allocator 1|0] [stride_px] [x_max half_width]
//                 [limit_blas 1|0]
// tune_allocator 0 leaves glibc malloc at its defaults (what the nodelet did before it tuned it);
// limit_blas 0 leaves OpenBLAS's own thread pool at its default (what the nodelet did before it held
// it to one thread, model::limitBlasThreads);
// stride_px as ~costmap/stride_px (0 = tiling); x_max, half_width (m) the BEV's extent (5 2.5 = spot.yaml).
// FRAMES.bin: N camera frames, 480 x 640 x 3 uint8 BGR (bench/runtime_bench.py writes them).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "sterling/core/arc_planner.hpp"
#include "sterling/core/bev_projector.hpp"
#include "sterling/core/costmap_tiler.hpp"
#include "sterling/model/costmapper.hpp"
#include "sterling/model/torch_cost_model.hpp"

using Clock = std::chrono::steady_clock;

static double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: runtime_bench MODEL.pt FRAMES.bin N [threads] [tune_allocator 1|0] [stride_px] "
                         "[x_max half_width] [limit_blas 1|0]\n");
    return 2;
  }
  const int n = std::atoi(argv[3]);
  const int threads = argc > 4 ? std::atoi(argv[4]) : 2;
  const bool tune = argc > 5 ? std::atoi(argv[5]) != 0 : true;
  const int stride_px = argc > 6 ? std::atoi(argv[6]) : 0;
  const double x_max = argc > 8 ? std::atof(argv[7]) : 5.0, half_width = argc > 8 ? std::atof(argv[8]) : 2.5;
  const bool limit_blas = argc > 9 ? std::atoi(argv[9]) != 0 : true;
  std::ifstream f(argv[2], std::ios::binary);
  std::vector<uint8_t> data((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (data.size() != static_cast<std::size_t>(n) * 480 * 640 * 3) {
    std::fprintf(stderr, "%s: expected %d frames of 640x480x3\n", argv[2], n);
    return 1;
  }
  // The Spot config's camera and BEV (config/spot.yaml).
  Eigen::Matrix3d K;
  K << 307.75, 0, 318.94, 0, 307.72, 243.94, 0, 0, 1;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  const double p = 15.0 * M_PI / 180.0;
  Eigen::Matrix3d level;
  level << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  Eigen::Matrix3d ry;
  ry << std::cos(p), 0, std::sin(p), 0, 1, 0, -std::sin(p), 0, std::cos(p);
  T.topLeftCorner<3, 3>() = ry * level;
  T.topRightCorner<3, 1>() = Eigen::Vector3d(0.35, 0.0, 0.73);
  const sterling::core::BevSpec spec{128.0, 0.0, x_max, half_width};
  const sterling::core::BevProjector projector(sterling::core::GroundPlaneCamera(K, T, 640, 480), spec);
  std::unique_ptr<sterling::model::TorchCostModel> loaded;
  try {
    loaded = std::make_unique<sterling::model::TorchCostModel>(argv[1], threads, tune, limit_blas);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  const sterling::model::TorchCostModel& model = *loaded;
  std::unique_ptr<sterling::model::Costmapper> costmapper;
  try {
    costmapper = std::make_unique<sterling::model::Costmapper>(model, spec, sterling::core::TilerParams{0, 0.5, stride_px});
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  if (!costmapper->strideRefusal().empty()) {
    std::fprintf(stderr, "stride_px %d: %s\n", stride_px, costmapper->strideRefusal().c_str());
    return 1;
  }
  sterling::core::ArcPlannerParams pp;
  const sterling::core::ArcPlanner planner(pp);
  std::vector<Eigen::Vector2d> scan;
  for (int i = 0; i < 271; ++i) {  // a wall 4 m ahead and a post to the left
    const double a = -2.35 + i * 4.7 / 270;
    scan.emplace_back(4.0, 4.0 * std::tan(std::clamp(a, -1.2, 1.2)));
  }
  // A 3D lidar's cloud projected to 2D (the planner's max_scan_points, 20000): the walls of a 2.4 m
  // corridor, 8 m long, 3 cm thick. Every point within reach of the arcs; deterministic.
  std::vector<Eigen::Vector2d> cloud;
  for (int i = 0; i < 20000; ++i)
    cloud.emplace_back(8.0 * ((i * 7919) % 20000) / 20000.0, (i % 2 ? 1.2 : -1.2) + 0.03 * (((i * 104729) % 1000) / 1000.0 - 0.5));
  std::vector<double> t_bev, t_cost, t_plan, t_cloud, t_total, cells;
  for (int k = 0; k < n; ++k) {
    const cv::Mat frame(480, 640, CV_8UC3, data.data() + static_cast<std::size_t>(k) * 480 * 640 * 3);
    const auto t0 = Clock::now();
    const auto bev = projector.warp(frame);
    const auto t1 = Clock::now();
    const auto frame_costs = costmapper->compute(bev.image, bev.valid, true);
    const auto& costmap = frame_costs.map;
    const auto t2 = Clock::now();
    const auto plan = planner.plan(Eigen::Vector2d(8.0, 1.0), scan, [&](double x, double y) { return costmap.at(x, y); }, 0.8);
    const auto t3 = Clock::now();
    if (plan.arcs.empty()) return 1;
    const auto dense = planner.plan(Eigen::Vector2d(8.0, 0.5), cloud, [&](double x, double y) { return costmap.at(x, y); }, 0.8);
    const auto t4 = Clock::now();
    if (dense.best < 0) return 1;  // the corridor is open ahead
    auto ms = [](auto a, auto b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
    if (k == 0) continue;  // warm-up
    t_bev.push_back(ms(t0, t1));
    t_cost.push_back(ms(t1, t2));
    t_plan.push_back(ms(t2, t3));
    t_cloud.push_back(ms(t3, t4));
    t_total.push_back(ms(t0, t3));
    cells.push_back(frame_costs.evaluated);
  }
  const double b = median(t_bev), c = median(t_cost), pl = median(t_plan), tot = median(t_total);
  const auto& tp = costmapper->tiler().params();
  std::printf("frames %d, %d threads%s, allocator %s, BEV %.1f m x +-%.1f m (%d x %d px), %s at %d px: "
              "%d x %d cells of %.3f m, median squares costed per frame %.0f\n",
              n - 1, threads, limit_blas ? "" : " (OpenBLAS pool at its default)", tune ? "tuned" : "glibc defaults",
              x_max, half_width, spec.height(), spec.width(),
              tp.dense() ? "dense" : "tiled", tp.stride(), costmapper->tiler().rows(), costmapper->tiler().cols(),
              costmapper->tiler().cellMetres(), median(cells));
  std::printf("  BEV warp          %7.2f ms\n", b);
  std::printf("  costmap           %7.2f ms  %6.1f Hz   target 15 Hz: %.2fx\n", c, 1000.0 / c, 1000.0 / c / 15.0);
  std::printf("  planner           %7.2f ms  %6.1f Hz   target 40 Hz: %.2fx\n", pl, 1000.0 / pl, 1000.0 / pl / 40.0);
  const double cl = median(t_cloud);
  std::printf("  planner, 20000-point cloud %7.2f ms  %6.1f Hz   target 40 Hz: %.2fx\n", cl, 1000.0 / cl, 1000.0 / cl / 40.0);
  std::printf("  camera -> cmd_vel %7.2f ms  %6.1f Hz\n", tot, 1000.0 / tot);
  std::printf("costmap_ms %.4f\n", c);
  return 0;
}
