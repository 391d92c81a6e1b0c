// sterling/BevNodelet: camera image + camera_info + the camera pose from tf2 -> bird's-eye view.
// Thin ROS glue over core::BevProjector (one precomputed remap per frame). Raw images come through
// image_transport; JPEG/PNG sensor_msgs/CompressedImage (~image_transport: compressed) is decoded
// here, because Debian ships no compressed image_transport plugin.
#include <cv_bridge/cv_bridge.h>
#include <image_transport/image_transport.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>

#include "sterling/Bev.h"
#include "sterling/core/bev_projector.hpp"
#include "sterling/core/image_check.hpp"
#include "sterling/ros/conversions.hpp"
#include "sterling/ros/diagnostics.hpp"
#include "sterling/ros/guard.hpp"
#include "sterling/ros/logger_service.hpp"
#include "sterling/ros/params.hpp"
#include "sterling/ros/zero_copy.hpp"

namespace sterling {
namespace {
std::string joined(const std::vector<double>& v) {
  std::string out;
  char buf[32];
  for (std::size_t i = 0; i < v.size(); ++i) {
    std::snprintf(buf, sizeof(buf), "%s%.4g", i ? ", " : "", v[i]);
    out += buf;
  }
  return out;
}
}  // namespace

class BevNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros_glue::installSafeGetLoggers();  // Debian's ~get_loggers frees the loggers: see logger_service.hpp
    nh_ = getNodeHandle();
    pnh_ = getPrivateNodeHandle();
    try {
      spec_ = ros_glue::loadBevSpec(pnh_);
      tf_tolerance_ = ros_glue::paramInRange(pnh_, "tf_tolerance", 0.5, 0.0, 60.0);
      max_image_pixels_ = ros_glue::paramInRange(pnh_, "max_image_pixels", static_cast<double>(core::kDefaultMaxImagePixels), 1.0, 1e9);
      base_frame_ = ros_glue::frameParam(pnh_, "base_frame", "base_link");
      transport_ = ros_glue::paramString(pnh_, "image_transport", "raw");
      // The intrinsics rule depends on it (core::intrinsicsFromCameraInfo): P for image_rect, K for image_raw.
      rectified_ = core::isRectifiedTopic(nh_.resolveName("camera/image"));
      if (transport_ != "raw" && transport_ != "compressed")
        throw std::invalid_argument("~image_transport must be raw or compressed, got '" + transport_ + "'");
      // Inside the try: the diagnostics read ~diagnostic_period, and an exception leaving onInit
      // would fail the load with no word of which parameter.
      diag_ = std::make_unique<ros_glue::NodeletDiagnostics>(
          nh_, pnh_, "sterling bev (" + getName() + ")", [this](diagnostic_updater::DiagnosticStatusWrapper& s) {
            std::lock_guard<std::mutex> lock(info_mutex_);
            s.add("camera_info received", have_info_ ? "yes" : "no");
            s.add("camera transform found", have_tf_ ? "yes" : "no");
            s.add("transport", transport_);
          });
    } catch (const std::exception& e) {
      NODELET_FATAL("BevNodelet: %s; the nodelet stays idle", e.what());
      return;
    }
    tf_buffer_ = std::make_shared<tf2_ros::Buffer>();
    tf_listener_ = std::make_shared<tf2_ros::TransformListener>(*tf_buffer_);
    it_ = std::make_shared<image_transport::ImageTransport>(nh_);
    std::lock_guard<std::mutex> lock(connect_mutex_);
    const ros::SubscriberStatusCallback cb = boost::bind(&BevNodelet::connectCb, this);
    pub_bev_ = nh_.advertise<sterling::Bev>("bev/bev", 2, cb, cb);
    pub_image_ = nh_.advertise<sensor_msgs::Image>("bev/image", 2, cb, cb);
    NODELET_INFO("BevNodelet: %d x %d px BEV, %.1f px/m, x in [%.2f, %.2f] m, |y| <= %.2f m, frame %s",
                 spec_.width(), spec_.height(), spec_.resolution, spec_.x_min, spec_.x_max, spec_.half_width,
                 base_frame_.c_str());
  }

  // Lazy subscription: only while someone listens to an output.
  void connectCb() {
    ros_glue::guarded(throttle_, "BevNodelet", "bev/bev (subscribing the camera)", [&] {
      std::lock_guard<std::mutex> lock(connect_mutex_);
      const bool wanted = pub_bev_.getNumSubscribers() > 0 || pub_image_.getNumSubscribers() > 0;
      if (!wanted && subscribed_) {
        sub_image_.shutdown();
        sub_compressed_.shutdown();
        sub_info_.shutdown();
        subscribed_ = false;
      } else if (wanted && !subscribed_) {
        if (transport_ == "compressed")
          sub_compressed_ = nh_.subscribe(nh_.resolveName("camera/image") + "/compressed", 2, &BevNodelet::compressedCb, this);
        else
          sub_image_ = it_->subscribe("camera/image", 2, &BevNodelet::imageCb, this);
        sub_info_ = nh_.subscribe("camera/camera_info", 2, &BevNodelet::infoCb, this);
        subscribed_ = true;
      }
    });
  }

  void infoCb(const sensor_msgs::CameraInfoConstPtr& msg) {
    diag_->serve("BevNodelet", sub_info_.getTopic(), [&] { return info(*msg); });
  }

  std::string info(const sensor_msgs::CameraInfo& m) {
    const sensor_msgs::CameraInfo* msg = &m;
    const core::CameraInfoIntrinsics in = ros_glue::cameraIntrinsics(*msg, rectified_);
    const Eigen::Matrix3d& K = in.K;
    if (!K.allFinite() || !(K(0, 0) > 0.0) || !(K(1, 1) > 0.0) || msg->width == 0 || msg->height == 0 ||
        static_cast<double>(msg->width) * msg->height > max_image_pixels_) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: camera_info with unusable intrinsics (fx %.3g, fy %.3g, %u x %u px) ignored",
                             sub_info_.getTopic().c_str(), K(0, 0), K(1, 1), msg->width, msg->height);
      return "camera_info with unusable intrinsics";
    }
    // Said when it changes, not per message: a driver publishes camera_info with every frame. The
    // camera_info of a rectified image carries the raw lens' D too: only a raw image is distorted.
    const bool distorted_raw = in.distorted && !rectified_;
    if (distorted_raw && !distorted_warned_)
      NODELET_WARN("%s: camera_info has lens distortion (D = [%s]) and the image topic %s is not rectified: the BEV "
                   "assumes an undistorted image and is distorted towards the image's edges; subscribe to the "
                   "rectified image (image_proc's image_rect; its P is then used)",
                   sub_info_.getTopic().c_str(), joined(msg->D).c_str(), nh_.resolveName("camera/image").c_str());
    distorted_warned_ = distorted_raw;
    std::lock_guard<std::mutex> lock(info_mutex_);
    K_ = K;
    width_ = static_cast<int>(msg->width);
    height_ = static_cast<int>(msg->height);
    have_info_ = true;
    return "";
  }

  void compressedCb(const sensor_msgs::CompressedImageConstPtr& msg) {
    diag_->serve("BevNodelet", sub_compressed_.getTopic(), [&] { return compressed(*msg); });
  }

  std::string compressed(const sensor_msgs::CompressedImage& m) {
    const sensor_msgs::CompressedImage* msg = &m;
    const std::string topic = sub_compressed_.getTopic();
    // The header is read before decoding: a small file can claim a huge image, and a truncated
    // JPEG decodes "successfully" with grey padding.
    core::CompressedImageInfo head;
    std::string why;
    if (!core::inspectCompressedImage(msg->data.data(), msg->data.size(), head, why)) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: compressed image refused (format '%s', %zu bytes): %s", topic.c_str(),
                             msg->format.c_str(), msg->data.size(), why.c_str());
      return "compressed image refused";
    }
    if (static_cast<double>(head.width) * head.height > max_image_pixels_) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: %s of %d x %d px is larger than ~max_image_pixels %.0f; not decoded",
                             topic.c_str(), head.format.c_str(), head.width, head.height, max_image_pixels_);
      return "compressed image larger than ~max_image_pixels";
    }
    {
      std::lock_guard<std::mutex> lock(info_mutex_);
      if (have_info_ && (head.width != width_ || head.height != height_)) {
        STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: image is %d x %d px but camera_info says %d x %d px; not decoded",
                               topic.c_str(), head.width, head.height, width_, height_);
        return "image size differs from camera_info";
      }
    }
    cv::Mat img;
    try {
      img = cv::imdecode(msg->data, cv::IMREAD_COLOR);
    } catch (const cv::Exception& e) {
      img.release();
    }
    if (img.empty()) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: cannot decode the compressed image (format '%s', %zu bytes)", topic.c_str(),
                             msg->format.c_str(), msg->data.size());
      return "cannot decode the compressed image";
    }
    return process(msg->header, img, sensor_msgs::image_encodings::BGR8, topic);
  }

  void imageCb(const sensor_msgs::ImageConstPtr& msg) {
    diag_->serve("BevNodelet", sub_image_.getTopic(), [&] { return image(msg); });
  }

  std::string image(const sensor_msgs::ImageConstPtr& msg) {
    namespace enc = sensor_msgs::image_encodings;
    const std::string topic = sub_image_.getTopic();
    const int channels = core::cameraEncodingChannels(msg->encoding);
    if (channels == 0) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: unsupported image encoding '%s' (accepted: %s)", topic.c_str(),
                         msg->encoding.c_str(), core::acceptedCameraEncodings());
      return "unsupported image encoding";
    }
    std::string why;
    if (!core::checkRawImageLayout(msg->width, msg->height, msg->step, static_cast<std::uint64_t>(channels), msg->data.size(),
                                   static_cast<std::uint64_t>(max_image_pixels_), why)) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: %s image refused: %s", topic.c_str(), msg->encoding.c_str(), why.c_str());
      return "image layout refused";
    }
    cv_bridge::CvImageConstPtr cv;
    try {
      cv = cv_bridge::toCvShare(msg);
    } catch (const cv_bridge::Exception& e) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: cannot read the image: %s", topic.c_str(), e.what());
      return "cv_bridge cannot read the image";
    }
    cv::Mat img = cv->image;
    std::string encoding = msg->encoding;
    if (encoding == enc::BGRA8 || encoding == enc::RGBA8) {  // drop alpha
      cv::cvtColor(cv->image, img, cv::COLOR_BGRA2BGR);
      encoding = encoding == enc::BGRA8 ? enc::BGR8 : enc::RGB8;
    } else if (encoding == enc::MONO8) {
      // Grey in all three channels, as `extract` trains on a mono camera's images (and as a grey
      // JPEG decodes): the cost model takes colour patches, so a mono8 BEV could not be costed.
      cv::cvtColor(cv->image, img, cv::COLOR_GRAY2BGR);
      encoding = enc::BGR8;
    }
    return process(msg->header, img, encoding, topic);
  }

  // Both transports end here with an 8-bit colour image in `encoding` (bgr8 or rgb8).
  std::string process(const std_msgs::Header& in_header, const cv::Mat& img, const std::string& out_encoding,
               const std::string& topic) {
    namespace enc = sensor_msgs::image_encodings;
    const auto t0 = std::chrono::steady_clock::now();
    Eigen::Matrix3d K;
    int width, height;
    {
      std::lock_guard<std::mutex> lock(info_mutex_);
      if (!have_info_) {
        STERLING_THROTTLED(throttle_, NODELET_INFO, "%s: waiting for camera_info on %s", topic.c_str(), sub_info_.getTopic().c_str());
        return "waiting for camera_info";
      }
      K = K_;
      width = width_;
      height = height_;
    }
    if (img.cols != width || img.rows != height) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: image is %d x %d px but camera_info says %d x %d px", topic.c_str(), img.cols,
                             img.rows, width, height);
      return "image size differs from camera_info";
    }
    if (in_header.frame_id.empty()) {  // tf2 would say "invalid argument"; say what is wrong with the image
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: image has an empty header.frame_id: the camera cannot be placed", topic.c_str());
      return "empty frame_id";
    }
    geometry_msgs::TransformStamped tf;
    try {
      tf = tf_buffer_->lookupTransform(base_frame_, in_header.frame_id, in_header.stamp);  // no wait: never block
    } catch (const tf2::TransformException& e) {
      // Waiting at start-up is normal (the robot's tf comes up after the camera); still waiting
      // after kTfWaitWarn s is a wrong frame or a missing publisher, and an error.
      const ros::Time now = ros::Time::now();
      if (!have_tf_ && waiting_since_.isZero()) waiting_since_ = now;
      if (!have_tf_ && (now - waiting_since_).toSec() < kTfWaitWarn)
        STERLING_THROTTLED(throttle_, NODELET_INFO, "%s: waiting for transform %s <- %s", topic.c_str(), base_frame_.c_str(),
                              in_header.frame_id.c_str());
      else if (!have_tf_)
        STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: still no transform %s <- %s after %.0f s: %s", topic.c_str(),
                               base_frame_.c_str(), in_header.frame_id.c_str(), (now - waiting_since_).toSec(), e.what());
      else
        STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: no transform %s <- %s at %.3f: %s", topic.c_str(), base_frame_.c_str(),
                               in_header.frame_id.c_str(), in_header.stamp.toSec(), e.what());
      return "no camera transform";
    }
    have_tf_ = true;
    // A static transform has stamp 0; a dynamic one must be close to the image.
    if (!tf.header.stamp.isZero() && std::abs((in_header.stamp - tf.header.stamp).toSec()) > tf_tolerance_) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: transform %s <- %s is stale: stamp %.3f, image stamp %.3f (tolerance %.2f s)",
                             topic.c_str(), base_frame_.c_str(), in_header.frame_id.c_str(), tf.header.stamp.toSec(),
                             in_header.stamp.toSec(), tf_tolerance_);
      return "stale camera transform";
    }
    const Eigen::Matrix4d T = tf2::transformToEigen(tf).matrix();
    try {
      const bool intrinsics_changed = !projector_ || !projector_->camera().K().isApprox(K, 1e-12) ||
                                      projector_->camera().width() != width || projector_->camera().height() != height;
      if (intrinsics_changed || !projector_->camera().baseFromCamera().isApprox(T, 1e-9)) {
        projector_ = std::make_unique<core::BevProjector>(core::GroundPlaneCamera(K, T, width, height), spec_);
        // A dynamic camera transform rebuilds the model on every frame: only the intrinsics' changes
        // are worth a line each.
        if (intrinsics_changed)
          NODELET_INFO("BevNodelet: camera model (re)built, the camera sees %.0f %% of the BEV",
                       100.0 * projector_->visibleFraction());
        else
          STERLING_THROTTLED(throttle_, NODELET_DEBUG, "BevNodelet: camera model rebuilt for a moved camera (%.0f %% of the BEV seen)",
                                 100.0 * projector_->visibleFraction());
      }
    } catch (const std::exception& e) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: cannot build the camera model: %s", topic.c_str(), e.what());
      return "cannot build the camera model";
    }
    core::BevImage bev;
    try {
      bev = projector_->warp(img);
    } catch (const std::exception& e) {
      STERLING_THROTTLED(throttle_, NODELET_ERROR, "%s: BEV warp failed: %s", topic.c_str(), e.what());
      return "BEV warp failed";
    }
    std_msgs::Header header = in_header;
    header.frame_id = base_frame_;
    if (pub_bev_.getNumSubscribers() > 0) {
      sterling::BevPtr out(new sterling::Bev);
      out->header = header;
      cv_bridge::CvImage(header, out_encoding, bev.image).toImageMsg(out->image);
      cv_bridge::CvImage(header, enc::MONO8, bev.valid).toImageMsg(out->valid);
      ros_glue::setBevGeometry(spec_, *out);
      ros_glue::rememberPublished(out.get());        // lets sterling/ZeroCopyProbe verify in-process delivery
      pub_bev_.publish(sterling::BevConstPtr(out));  // shared with in-process subscribers; never touched again
    }
    if (pub_image_.getNumSubscribers() > 0)
      pub_image_.publish(cv_bridge::CvImage(header, out_encoding, bev.image).toImageMsg());
    diag_->published("bev/bev", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    return "";
  }

  ros::NodeHandle nh_, pnh_;
  core::BevSpec spec_;
  std::string base_frame_, transport_;
  double tf_tolerance_ = 0.5, max_image_pixels_ = 16777216.0;
  std::shared_ptr<tf2_ros::Buffer> tf_buffer_;
  std::shared_ptr<tf2_ros::TransformListener> tf_listener_;
  std::shared_ptr<image_transport::ImageTransport> it_;
  std::mutex connect_mutex_, info_mutex_;
  image_transport::Subscriber sub_image_;
  ros::Subscriber sub_compressed_, sub_info_;
  bool subscribed_ = false;
  ros::Publisher pub_bev_, pub_image_;
  bool have_info_ = false;              // under info_mutex_
  bool distorted_warned_ = false;       // the camera_info subscriber's own (one callback at a time)
  bool rectified_ = false;              // the image topic's name says rectified ("rect")
  std::atomic<bool> have_tf_{false};  // read by the diagnostics timer
  ros::Time waiting_since_;           // first image without its transform, before any was found
  static constexpr double kTfWaitWarn = 10.0;  // s of waiting for the first transform before it is an error
  Eigen::Matrix3d K_;
  int width_ = 0, height_ = 0;
  std::unique_ptr<core::BevProjector> projector_;
  ros_glue::KeyedThrottle throttle_{5.0};  // this instance's error throttle (STERLING_THROTTLED)
  // Last: destroyed first, so its timer callback never reads a member already gone.
  std::unique_ptr<ros_glue::NodeletDiagnostics> diag_;
};

}  // namespace sterling

PLUGINLIB_EXPORT_CLASS(sterling::BevNodelet, nodelet::Nodelet)
