// Animated WebP files (libwebp's WebPAnimEncoder): frames are added one at a time, each encoded
// as it comes, so that a long episode is never held in memory.
#ifndef QWR_RENDER_WEBP_WRITER_H_
#define QWR_RENDER_WEBP_WRITER_H_

#include <string>

#include "render/frame.h"

struct WebPAnimEncoder;

namespace qwr::render {

class AnimatedWebp {
 public:
  // Frames of width x height, lossy at `quality` in [0, 100], looping forever.
  AnimatedWebp(int width, int height, float quality = 75);
  ~AnimatedWebp();
  AnimatedWebp(const AnimatedWebp&) = delete;
  AnimatedWebp& operator=(const AnimatedWebp&) = delete;

  // Appends `frame` (of the size given), shown for `duration_ms`; core::RuntimeError if libwebp
  // refuses it or its size differs.
  void Add(const Frame& frame, int duration_ms);
  int frames() const { return frames_; }
  // Assembles the animation and returns the bytes of its file; core::RuntimeError (naming
  // `what`) if there is no frame. The last call: no frame may be added after it.
  std::string Encode(const std::string& what = "");
  // Encode, written to `path` (atomically: a temporary file renamed); core::RuntimeError if
  // there is no frame or the file cannot be written.
  void Write(const std::string& path);

 private:
  WebPAnimEncoder* encoder_ = nullptr;
  int width_, height_;
  float quality_;
  int frames_ = 0;
  int timestamp_ms_ = 0;
};

}  // namespace qwr::render

#endif  // QWR_RENDER_WEBP_WRITER_H_
