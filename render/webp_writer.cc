// The animation encoder, frame by frame, and the file it assembles.
#include "render/webp_writer.h"

#include <webp/encode.h>
#include <webp/mux.h>

#include <string>

#include "core/error.h"
#include "core/serialize.h"

namespace qwr::render {

AnimatedWebp::AnimatedWebp(int width, int height, float quality)
    : width_(width), height_(height), quality_(quality) {
  WebPAnimEncoderOptions options;
  if (!WebPAnimEncoderOptionsInit(&options)) {
    throw core::RuntimeError("libwebp: the animation encoder's version does not match");
  }
  options.anim_params.loop_count = 0;  // forever
  encoder_ = WebPAnimEncoderNew(width, height, &options);
  if (encoder_ == nullptr) {
    throw core::RuntimeError("libwebp: no animation encoder for " + std::to_string(width) + "x" +
                             std::to_string(height) + " frames");
  }
}

AnimatedWebp::~AnimatedWebp() { WebPAnimEncoderDelete(encoder_); }

void AnimatedWebp::Add(const Frame& frame, int duration_ms) {
  if (frame.width != width_ || frame.height != height_) {
    throw core::RuntimeError("animated WebP: a frame of " + std::to_string(frame.width) + "x" +
                             std::to_string(frame.height) + " in an animation of " +
                             std::to_string(width_) + "x" + std::to_string(height_));
  }
  WebPConfig config;
  WebPPicture picture;
  if (!WebPConfigInit(&config) || !WebPPictureInit(&picture)) {
    throw core::RuntimeError("libwebp: the encoder's version does not match");
  }
  config.quality = quality_;
  config.method = 1;  // fast: a video has many frames
  picture.width = width_;
  picture.height = height_;
  picture.use_argb = 1;
  const bool imported = WebPPictureImportRGB(&picture, frame.rgb.data(), width_ * 3) != 0;
  const bool added =
      imported && WebPAnimEncoderAdd(encoder_, &picture, timestamp_ms_, &config) != 0;
  WebPPictureFree(&picture);
  if (!added) {
    throw core::RuntimeError(std::string("libwebp: cannot add frame ") + std::to_string(frames_) +
                             ": " + WebPAnimEncoderGetError(encoder_));
  }
  ++frames_;
  timestamp_ms_ += duration_ms;
}

std::string AnimatedWebp::Encode(const std::string& what) {
  if (frames_ == 0) throw core::RuntimeError("animated WebP " + what + ": no frames");
  WebPData data;
  WebPDataInit(&data);
  if (!WebPAnimEncoderAdd(encoder_, nullptr, timestamp_ms_, nullptr) ||
      !WebPAnimEncoderAssemble(encoder_, &data)) {
    throw core::RuntimeError(std::string("libwebp: cannot assemble the animation: ") +
                             WebPAnimEncoderGetError(encoder_));
  }
  std::string bytes(reinterpret_cast<const char*>(data.bytes), data.size);
  WebPDataClear(&data);
  return bytes;
}

void AnimatedWebp::Write(const std::string& path) { core::WriteFileAtomic(path, Encode(path)); }

}  // namespace qwr::render
