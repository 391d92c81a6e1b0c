// sterling/CostmapNodelet: BEV -> tiles of the model's patch size -> one batched TorchScript forward
// (or, with ~costmap/stride_px below the patch size, the model's fully convolutional `dense` method
// over the whole BEV) -> nav_msgs/OccupancyGrid (0-100, -1 unseen) and a cost image for inspection.
#include <cv_bridge/cv_bridge.h>
#include <diagnostic_msgs/DiagnosticStatus.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/image_encodings.h>
#include <std_srvs/Trigger.h>
#include <tf2_geometry_msgs/tf2_geometry_msgs.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <mutex>

#include "sterling/Bev.h"
#include "sterling/SetPreferenceOrder.h"
#include "sterling/core/costmap_overlay.hpp"
#include "sterling/core/costmap_tiler.hpp"
#include "sterling/core/image_check.hpp"
#include "sterling/model/costmapper.hpp"
#include "sterling/model/torch_cost_model.hpp"
#include "sterling/ros/conversions.hpp"
#include "sterling/ros/diagnostics.hpp"
#include "sterling/ros/guard.hpp"
#include "sterling/ros/logger_service.hpp"
#include "sterling/ros/params.hpp"

namespace sterling {

class CostmapNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros_glue::installSafeGetLoggers();  // Debian's ~get_loggers frees the loggers: see logger_service.hpp
    nh_ = getNodeHandle();
    pnh_ = getPrivateNodeHandle();
    try {
      ros_glue::rejectUnknownKeys(pnh_, "costmap", {"threads", "min_valid_fraction", "stride_px", "novelty", "novel_cost",
                                                    "frame", "preference_order"});
      threads_ = ros_glue::paramInRange(pnh_, "costmap/threads", 2, 0, 64);
      min_valid_ = ros_glue::paramInRange(pnh_, "costmap/min_valid_fraction", core::TilerParams{}.min_valid_fraction, 0.0, 1.0);
      stride_px_ = ros_glue::paramInRange(pnh_, "costmap/stride_px", core::TilerParams{}.stride_px, 0, 1024);
      novelty_.enabled = ros_glue::paramBool(pnh_, "costmap/novelty", core::NoveltyParams{}.enabled);
      novelty_.novel_cost = ros_glue::paramInRange(pnh_, "costmap/novel_cost", core::NoveltyParams{}.novel_cost, 0.0, 1.0);
      model_path_ = ros_glue::paramString(pnh_, "model", "");
      // "" (the default): the BEV's own frame, placed without tf. It was "base_link" whatever the
      // robot's base frame, so a robot whose base is not named base_link needed a tf base_link <- base
      // for every costmap, and published none without it.
      frame_ = ros_glue::checkedFrame(pnh_, "costmap/frame", ros_glue::paramString(pnh_, "costmap/frame", ""));
      order_ = ros_glue::paramString(pnh_, "costmap/preference_order", "");
      std::string loaded;
      loadModel(model_path_, loaded);  // before the diagnostics, so that their first report has the model's state
      diag_ = std::make_unique<ros_glue::NodeletDiagnostics>(
          nh_, pnh_, "sterling costmap (" + getName() + ")",
          [this](diagnostic_updater::DiagnosticStatusWrapper& s) { modelDiagnostics(s); });
    } catch (const std::exception& e) {
      NODELET_FATAL("CostmapNodelet: %s; the nodelet stays idle", e.what());
      return;
    }
    tf_buffer_ = std::make_shared<tf2_ros::Buffer>();
    tf_listener_ = std::make_shared<tf2_ros::TransformListener>(*tf_buffer_);
    reload_srv_ = pnh_.advertiseService("reload_model", &CostmapNodelet::reloadCb, this);
    order_srv_ = pnh_.advertiseService("set_preference_order", &CostmapNodelet::orderCb, this);
    std::lock_guard<std::mutex> lock(connect_mutex_);
    const ros::SubscriberStatusCallback cb = boost::bind(&CostmapNodelet::connectCb, this);
    pub_grid_ = nh_.advertise<nav_msgs::OccupancyGrid>("costmap", 2, cb, cb);
    pub_image_ = nh_.advertise<sensor_msgs::Image>("costmap/image", 2, cb, cb);
  }

  // The model's state and the costs it returned that were not finite or outside [0, 1] (published
  // as unseen), beside NodeletDiagnostics' counts, rates and latency.
  void modelDiagnostics(diagnostic_updater::DiagnosticStatusWrapper& s) {
    std::lock_guard<std::mutex> lock(model_mutex_);
    s.add("model", model_path_.empty() ? "(none)" : model_path_);
    s.add("model loaded", model_ ? "yes" : "no");
    if (!reload_error_.empty()) s.add("last reload refused", reload_error_);
    if (model_) {
      s.add("model method", model_->info().method);
      s.add("model preference order", model_->info().preference_order);
      s.add("model dense stride (px)", model_->info().dense_stride_px);
    }
    s.add("preference order", order_.empty() ? "the model's own costs" : order_);
    if (costmapper_ && costmapper_->preferenceOrder()) s.add("preference order (clusters)", costmapper_->preferenceOrder()->canonical());
    if (!order_error_.empty()) s.add("preference order refused", order_error_);
    s.add("stride requested (px)", stride_px_);
    if (costmapper_) s.add("stride used (px)", costmapper_->tiler().params().stride());
    if (!stride_why_.empty()) s.add("stride refused", stride_why_);
    s.add("novelty", !novelty_.enabled ? "off (~costmap/novelty false)"
                     : costmapper_ && costmapper_->scoresNovelty() ? "scored, novel cost " + std::to_string(novelty_.novel_cost)
                     : novelty_why_.empty() ? "not yet known (no frame)" : "not available");
    if (!novelty_why_.empty()) s.add("novelty refused", novelty_why_);
    s.add("novel cells (last frame)", last_novel_);
    s.add("novel cells", novel_cells_);
    s.add("frames costed", frames_);
    s.add("invalid cost cells", invalid_cells_);
    s.add("frames with invalid costs", invalid_frames_);
    s.add("last inference (ms)", last_ms_);
    if (!model_)
      s.mergeSummary(diagnostic_msgs::DiagnosticStatus::ERROR, model_error_);
    else if (!reload_error_.empty())
      s.mergeSummary(diagnostic_msgs::DiagnosticStatus::WARN, "~reload_model refused: the earlier model in use");
    else if (invalid_frames_ > 0)
      s.mergeSummary(diagnostic_msgs::DiagnosticStatus::WARN, "model returned invalid costs (cells unseen)");
    else if (!order_error_.empty())
      s.mergeSummary(diagnostic_msgs::DiagnosticStatus::WARN, "~costmap/preference_order not applied: the model's own costs");
    else if (!stride_why_.empty())
      s.mergeSummary(diagnostic_msgs::DiagnosticStatus::WARN, "~costmap/stride_px not available: tiling");
    else if (!novelty_why_.empty())
      s.mergeSummary(diagnostic_msgs::DiagnosticStatus::WARN, "model scores no novelty: unseen terrain costs as its nearest cluster");
  }

  // Loads and contract-checks the model at `path`; `message` says what happened (the service's
  // response). At start a failure leaves no model (nothing is published, an error on every frame).
  // A failed ~reload_model keeps the model in use: a mistyped path or a half-copied file must not
  // take the robot's costmap away (the planner would stop on a stale costmap in the middle of a
  // mission). The load runs on this nodelet's single-threaded callback queue, so BEVs, services and
  // the diagnostics timer wait for it.
  bool loadModel(const std::string& path, std::string& message) {
    std::unique_ptr<model::TorchCostModel> loaded;
    std::string error;
    if (path.empty()) {
      error = "no model: set the ~model parameter to an exported TorchScript file";
    } else {
      try {
        loaded = std::make_unique<model::TorchCostModel>(path, threads_);
      } catch (const std::exception& e) {
        error = e.what();
      }
    }
    std::lock_guard<std::mutex> lock(model_mutex_);
    if (!loaded) {
      message = refuseModel(error);
      return false;
    }
    costmapper_.reset();  // holds a reference to the model it replaces
    model_ = std::move(loaded);
    model_path_ = path;
    model_error_.clear();
    reload_error_.clear();
    novelty_why_.clear();  // the next frame's Costmapper says again, for this model
    // The invalid-cost counts are of the model in use: a model that returned NaN, replaced, no
    // longer keeps the status WARN.
    invalid_frames_ = invalid_cells_ = 0;
    message = "loaded " + path;
    const auto& info = model_->info();
    // The stride's fit to this model is known now, not at the first frame: said once, here.
    model::Costmapper::resolve(*model_, core::TilerParams{info.patch_px, min_valid_, stride_px_}, stride_why_);
    if (!stride_why_.empty())
      NODELET_ERROR("CostmapNodelet: ~costmap/stride_px %d with model %s: %s; tiling at %d px instead", stride_px_,
                    path.c_str(), stride_why_.c_str(), info.patch_px);
    NODELET_INFO("CostmapNodelet: model %s (%s, %d px patches of %.3f m, %.1f px/m, order %s), %d threads", path.c_str(),
                 info.method.c_str(), info.patch_px, info.patch_m, info.px_per_m, info.preference_order.c_str(), threads_);
    return true;
  }

  // Why a model was refused, recorded under model_mutex_: with a model in use the refusal keeps it
  // (reload_error_, a WARN); without one it is why nothing is published (model_error_, an ERROR).
  // Returns the message for the log and the service's response.
  std::string refuseModel(const std::string& error) {
    std::string message;
    if (model_) {
      reload_error_ = error;
      message = "~reload_model refused: " + error + "; the model in use stays: " + model_path_;
    } else {
      model_error_ = error;
      reload_error_.clear();
      message = error + "; publishing nothing until ~reload_model succeeds";
    }
    NODELET_ERROR("CostmapNodelet: %s", message.c_str());
    return message;
  }

  // The runtime preference order onto the costmapper (under model_mutex_); a refusal keeps the
  // model's own costs and says why (a reloaded model may lack clusters the order named).
  bool applyOrder() {
    order_error_.clear();
    if (!costmapper_) return true;
    order_error_ = costmapper_->applyOrderOrOwnCosts(order_);
    if (order_error_.empty()) return true;
    NODELET_ERROR("CostmapNodelet: preference order '%s' not applied: %s; using the model's own costs", order_.c_str(),
                  order_error_.c_str());
    return false;
  }

  // ~set_preference_order: checked against the model's clusters before it replaces the order in
  // force, so a typo never leaves the robot with costs nobody asked for.
  bool orderCb(sterling::SetPreferenceOrder::Request& req, sterling::SetPreferenceOrder::Response& res) {
    res.success = false;
    ros_glue::guarded(throttle_, "CostmapNodelet", pnh_.resolveName("set_preference_order"), [&] {
      std::lock_guard<std::mutex> lock(model_mutex_);
      if (!model_) {
        res.message = "no model loaded: " + model_error_;
        return;
      }
      std::shared_ptr<const core::PreferenceOrder> parsed;
      try {
        if (!req.order.empty()) parsed = model::Costmapper::parseOrder(*model_, req.order);
      } catch (const std::exception& e) {
        res.message = e.what();
        NODELET_ERROR("CostmapNodelet: %s refused '%s': %s", pnh_.resolveName("set_preference_order").c_str(),
                      req.order.c_str(), e.what());
        return;
      }
      order_ = req.order;
      res.success = applyOrder();
      res.clusters = parsed ? parsed->canonical() : "";
      res.message = order_.empty() ? "the model's own costs" : "in force from the next frame: " + order_;
      if (parsed && !parsed->ignored().empty()) {
        res.message += "; terrains without a cluster in this model, ignored:";
        for (const auto& n : parsed->ignored()) res.message += " " + n;
      }
      NODELET_INFO("CostmapNodelet: preference order %s", res.message.c_str());
    });
    if (!res.success && res.message.empty()) res.message = "refused (see the log)";
    return true;
  }

  bool reloadCb(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    res.success = false;
    ros_glue::guarded(throttle_, "CostmapNodelet", pnh_.resolveName("reload_model"), [&] {
      std::string path;
      try {
        path = ros_glue::paramString(pnh_, "model", model_path_);  // a number is refused, not ignored
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(model_mutex_);
        res.message = refuseModel(e.what());
        return;
      }
      res.success = loadModel(path, res.message);
    });
    if (!res.success && res.message.empty()) res.message = "reload failed (see the log)";
    return true;
  }

  void connectCb() {
    ros_glue::guarded(throttle_, "CostmapNodelet", "costmap (subscribing bev/bev)", [&] {
      std::lock_guard<std::mutex> lock(connect_mutex_);
      const bool wanted = pub_grid_.getNumSubscribers() > 0 || pub_image_.getNumSubscribers() > 0;
      if (!wanted && sub_bev_)
        sub_bev_.shutdown();
      else if (wanted && !sub_bev_)
        sub_bev_ = nh_.subscribe("bev/bev", 2, &CostmapNodelet::bevCb, this);
    });
  }

  void bevCb(const sterling::BevConstPtr& msg) {
    diag_->serve("CostmapNodelet", sub_bev_.getTopic(), [&] { return costmap(msg); });
  }

  // Returns why the BEV was refused (logged here), or "" when it was costed and published.
  std::string costmap(const sterling::BevConstPtr& msg) {
    const std::string topic = sub_bev_.getTopic();
    std::lock_guard<std::mutex> lock(model_mutex_);
    if (!model_) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "CostmapNodelet: %s", model_error_.c_str());
      return "no model loaded";
    }
    const auto& info = model_->info();
    core::BevSpec spec = ros_glue::toBevSpec(*msg);
    try {
      spec.validate();
    } catch (const std::exception& e) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: bad BEV geometry: %s", topic.c_str(), e.what());
      return "bad BEV geometry";
    }
    std::string why;
    if (!core::bevMatchesModelResolution(spec.resolution, info.px_per_m, why)) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: %s (model %s: patch %d px = %.3f m)", topic.c_str(), why.c_str(),
                         model_path_.c_str(), info.patch_px, info.patch_m);
      return "BEV resolution differs from the model's";
    }
    namespace enc = sensor_msgs::image_encodings;
    const std::string& e = msg->image.encoding;
    if ((e != enc::BGR8 && e != enc::RGB8) || msg->valid.encoding != enc::MONO8) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: BEV encodings '%s' / '%s' (accepted: bgr8 or rgb8, and a mono8 mask)",
                             topic.c_str(), e.c_str(), msg->valid.encoding.c_str());
      return "BEV encoding not accepted";
    }
    if (!costmapper_ || costmapper_->bev().resolution != spec.resolution || costmapper_->bev().x_min != spec.x_min ||
        costmapper_->bev().x_max != spec.x_max || costmapper_->bev().half_width != spec.half_width) {
      try {
        costmapper_.reset();
        costmapper_ = std::make_unique<model::Costmapper>(*model_, spec, core::TilerParams{info.patch_px, min_valid_, stride_px_},
                                                          novelty_);
        stride_why_ = costmapper_->strideRefusal();  // as loadModel() said
        novelty_why_ = costmapper_->noveltyRefusal();
        // Throttled: BEVs of alternating geometry (two publishers) rebuild the tiler on every frame.
        if (!novelty_why_.empty()) STERLING_THROTTLED(throttle_, NODELET_WARN, "CostmapNodelet: ~costmap/novelty: %s", novelty_why_.c_str());
        applyOrder();
      } catch (const std::exception& ex) {
        STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: %s", topic.c_str(), ex.what());
        return "no costmap tiler for this geometry";
      }
    }
    // Sizes first (64-bit arithmetic), so cv_bridge never sees an image it cannot hold.
    if (msg->image.width != static_cast<uint32_t>(spec.width()) || msg->image.height != static_cast<uint32_t>(spec.height()) ||
        msg->valid.width != msg->image.width || msg->valid.height != msg->image.height) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: BEV image %u x %u px and mask %u x %u px do not match the geometry (%d x %d px)",
                             topic.c_str(), msg->image.width, msg->image.height, msg->valid.width, msg->valid.height,
                             spec.width(), spec.height());
      return "BEV size does not match its geometry";
    }
    const std::uint64_t max_px = static_cast<std::uint64_t>(spec.width()) * spec.height();
    if (!core::checkRawImageLayout(msg->image.width, msg->image.height, msg->image.step, 3, msg->image.data.size(), max_px,
                                   why) ||
        !core::checkRawImageLayout(msg->valid.width, msg->valid.height, msg->valid.step, 1, msg->valid.data.size(), max_px,
                                   why)) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: BEV refused: %s", topic.c_str(), why.c_str());
      return "BEV layout refused";
    }
    cv::Mat image, valid;
    try {
      image = cv_bridge::toCvShare(msg->image, msg)->image;
      valid = cv_bridge::toCvShare(msg->valid, msg)->image;
    } catch (const cv_bridge::Exception& ex) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: cannot read the BEV: %s", topic.c_str(), ex.what());
      return "cv_bridge cannot read the BEV";
    }
    if (image.cols != spec.width() || image.rows != spec.height() || valid.size() != image.size()) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: BEV image %d x %d px and mask %d x %d px do not match the geometry (%d x %d px)",
                             topic.c_str(), image.cols, image.rows, valid.cols, valid.rows, spec.width(), spec.height());
      return "BEV size does not match its geometry";
    }
    const auto t0 = std::chrono::steady_clock::now();
    core::TerrainCostmap costmap;
    try {
      model::CostmapFrame frame = costmapper_->compute(image, valid, e == enc::BGR8);
      ++frames_;
      if (frame.invalid > 0) {
        invalid_cells_ += static_cast<std::uint64_t>(frame.invalid);
        ++invalid_frames_;
        STERLING_THROTTLED(throttle_, NODELET_ERROR, "CostmapNodelet: model %s returned %d of %d costs that are not finite or outside "
                               "[0, 1]; those cells are unseen (%llu cells in %llu of %llu frames so far)",
                               model_path_.c_str(), frame.invalid, frame.evaluated,
                               static_cast<unsigned long long>(invalid_cells_),
                               static_cast<unsigned long long>(invalid_frames_), static_cast<unsigned long long>(frames_));
      }
      last_novel_ = frame.novel;
      novel_cells_ += static_cast<std::uint64_t>(frame.novel);
      costmap = std::move(frame.map);
    } catch (const std::exception& ex) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: cost inference failed: %s", topic.c_str(), ex.what());
      return "cost inference failed";
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    last_ms_ = ms;
    STERLING_THROTTLED(throttle_, NODELET_DEBUG, "CostmapNodelet: %d cells in %.1f ms", costmap.rows * costmap.cols, ms);
    if (pub_grid_.getNumSubscribers() > 0 && publishGrid(*msg, costmap)) diag_->published("costmap", ms / 1000.0);
    if (pub_image_.getNumSubscribers() > 0) publishImage(*msg, image, costmap, e);
    return "";
  }

  bool publishGrid(const sterling::Bev& bev, const core::TerrainCostmap& m) {
    nav_msgs::OccupancyGridPtr grid(new nav_msgs::OccupancyGrid);
    ros_glue::toOccupancyGrid(m, bev.header, *grid);  // origin in the BEV's frame
    if (!frame_.empty() && frame_ != bev.header.frame_id) {
      if (bev.header.stamp.isZero()) {  // tf at time 0 is "the newest": it would place the grid anywhere
        STERLING_THROTTLED(throttle_, NODELET_ERROR, "CostmapNodelet: a BEV stamped 0 cannot be placed in %s; costmap not published",
                               frame_.c_str());
        return false;
      }
      try {
        const auto tf = tf_buffer_->lookupTransform(frame_, bev.header.frame_id, bev.header.stamp);  // no wait
        tf2::doTransform(grid->info.origin, grid->info.origin, tf);
        grid->header.frame_id = frame_;
      } catch (const tf2::TransformException& ex) {
        STERLING_THROTTLED(throttle_, NODELET_ERROR, "CostmapNodelet: no transform %s <- %s at %.3f: %s; costmap not published",
                               frame_.c_str(), bev.header.frame_id.c_str(), bev.header.stamp.toSec(), ex.what());
        return false;
      }
    }
    pub_grid_.publish(nav_msgs::OccupancyGridConstPtr(grid));
    return true;
  }

  void publishImage(const sterling::Bev& bev, const cv::Mat& image, const core::TerrainCostmap& m, const std::string& e) {
    // Legend: whose ranking these costs follow (the runtime order, or the one the model was fitted to).
    std::string legend = order_.empty() || !order_error_.empty() ? "fitted: " + model_->info().preference_order
                                                                 : "runtime: " + order_;
    if (costmapper_ && costmapper_->scoresNovelty()) {
      char cost[16];
      std::snprintf(cost, sizeof cost, "%.2f", novelty_.novel_cost);
      legend += " | magenta x: novel terrain, cost " + std::string(cost);
    }
    const cv::Mat out = core::costmapOverlay(image, e == sensor_msgs::image_encodings::BGR8, m, legend);
    pub_image_.publish(cv_bridge::CvImage(bev.header, sensor_msgs::image_encodings::BGR8, out).toImageMsg());
  }

  ros::NodeHandle nh_, pnh_;
  std::string model_path_, frame_, model_error_;  // the model in use, and why there is none
  std::string reload_error_;  // why the last ~reload_model was refused while a model stayed in use ("" otherwise)
  int threads_ = 2;
  std::uint64_t frames_ = 0, invalid_frames_ = 0, invalid_cells_ = 0;
  double last_ms_ = 0.0;
  double min_valid_ = 0.5;
  int stride_px_ = 0;
  std::string order_, order_error_;  // the runtime preference order ("" = the model's), why it was not applied
  std::string stride_why_;  // why the requested stride is not used with this model ("" when it is)
  core::NoveltyParams novelty_;  // ~costmap/novelty, ~costmap/novel_cost
  std::string novelty_why_;      // why novelty is not scored with this model ("" when it is or is off)
  int last_novel_ = 0;
  std::uint64_t novel_cells_ = 0;
  std::mutex connect_mutex_, model_mutex_;
  std::unique_ptr<model::TorchCostModel> model_;
  std::unique_ptr<model::Costmapper> costmapper_;  // after model_: destroyed first
  std::shared_ptr<tf2_ros::Buffer> tf_buffer_;
  std::shared_ptr<tf2_ros::TransformListener> tf_listener_;
  ros::ServiceServer reload_srv_, order_srv_;
  ros::Subscriber sub_bev_;
  ros::Publisher pub_grid_, pub_image_;
  ros_glue::KeyedThrottle throttle_{5.0};  // this instance's error throttle (STERLING_THROTTLED)
  // Last: destroyed first, so its timer callback never reads a member already gone.
  std::unique_ptr<ros_glue::NodeletDiagnostics> diag_;
};

}  // namespace sterling

PLUGINLIB_EXPORT_CLASS(sterling::CostmapNodelet, nodelet::Nodelet)
