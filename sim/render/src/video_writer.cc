#include "pettwin/sim/video_writer.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <system_error>

extern "C" {
#include <libavutil/opt.h>
}

#include "src/ffmpeg.h"

namespace pettwin::sim {
namespace {

using ffmpeg::ErrorText;

// x264's speed against size: "veryfast" keeps encoding a small share of a frame's time
// (docs/benchmarks.md); CRF 20 keeps the 0.8 mm strings and the overlay text sharp.
constexpr const char* kPreset = "veryfast";
constexpr const char* kCrf = "20";
// A key frame every two seconds, so a player can seek in a long run.
constexpr double kKeyFrameIntervalS = 2;

}  // namespace

struct VideoWriter::State {
  std::filesystem::path path;
  std::filesystem::path temporary;
  int width = 0;
  int height = 0;
  double fps = 0;
  AVFormatContext* format = nullptr;
  AVStream* stream = nullptr;
  ffmpeg::CodecContextPtr codec;
  ffmpeg::FramePtr yuv;
  ffmpeg::PacketPtr packet;
  ffmpeg::SwsPtr convert;
  int frames = 0;
  bool finished = false;

  [[noreturn]] void Fail(const std::string& what) const {
    throw VideoError(path.string() + ": " + what);
  }

  // Moves every packet the encoder has ready into the file.
  void Drain() {
    int error = 0;
    while ((error = avcodec_receive_packet(codec.get(), packet.get())) == 0) {
      if (packet->duration == 0) packet->duration = 1;  // one frame, in the codec's time base
      av_packet_rescale_ts(packet.get(), codec->time_base, stream->time_base);
      packet->stream_index = stream->index;
      if ((error = av_interleaved_write_frame(format, packet.get())) < 0) {
        Fail("cannot write: " + ErrorText(error));
      }
    }
    if (error != AVERROR(EAGAIN) && error != AVERROR_EOF) {
      Fail("cannot encode: " + ErrorText(error));
    }
  }

  ~State() {
    if (format != nullptr) {
      avio_closep(&format->pb);
      avformat_free_context(format);
    }
    if (!finished && !temporary.empty()) {
      std::error_code ignored;
      std::filesystem::remove(temporary, ignored);
    }
  }
};

VideoWriter::VideoWriter(const std::filesystem::path& path, int width, int height, double fps)
    : state_(std::make_unique<State>()) {
  State& s = *state_;
  s.path = path;
  s.width = width;
  s.height = height;
  s.fps = fps;
  if (width <= 0 || height <= 0 || width % 2 != 0 || height % 2 != 0) {
    s.Fail(
        fmt::format("video size {}x{}: width and height must be positive and even (H.264 in "
                    "yuv420p)",
                    width, height));
  }
  if (!(fps > 0 && fps <= kMaxFps)) {
    s.Fail(fmt::format("frame rate {}: must lie in (0, {}] frames per second", fps, kMaxFps));
  }
  ffmpeg::QuietLogs();
  std::error_code error_code;
  if (std::filesystem::is_directory(path, error_code)) s.Fail("is a folder, not a file");
  const std::filesystem::path folder = path.has_parent_path() ? path.parent_path() : ".";
  if (!std::filesystem::is_directory(folder, error_code)) {
    s.Fail("cannot write: no folder " + folder.string() + " (create it first)");
  }

  s.temporary = path.string() + ".tmp." + std::to_string(static_cast<long>(::getpid()));
  // The muxer reopens the file by this name to move its index to the front.
  if (avformat_alloc_output_context2(&s.format, nullptr, "mp4", s.temporary.c_str()) < 0 ||
      s.format == nullptr) {
    s.Fail("libavformat has no MP4 muxer");
  }
  const AVCodec* encoder = avcodec_find_encoder_by_name("libx264");
  if (encoder == nullptr) s.Fail("libavcodec has no libx264 encoder");
  s.codec.reset(avcodec_alloc_context3(encoder));
  s.yuv.reset(av_frame_alloc());
  s.packet.reset(av_packet_alloc());
  if (!s.codec || !s.yuv || !s.packet) s.Fail("out of memory");

  const AVRational frame_rate = av_d2q(fps, 100'000);
  AVCodecContext& c = *s.codec;
  c.width = width;
  c.height = height;
  c.pix_fmt = AV_PIX_FMT_YUV420P;
  c.time_base = av_inv_q(frame_rate);
  c.framerate = frame_rate;
  c.gop_size = std::max(1, static_cast<int>(std::lround(kKeyFrameIntervalS * fps)));
  // swscale converts with the BT.601 matrix into the limited range: say so in the stream.
  c.colorspace = AVCOL_SPC_SMPTE170M;
  c.color_range = AVCOL_RANGE_MPEG;
  if ((s.format->oformat->flags & AVFMT_GLOBALHEADER) != 0) c.flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  av_opt_set(c.priv_data, "preset", kPreset, 0);
  av_opt_set(c.priv_data, "crf", kCrf, 0);
  if (const int error = avcodec_open2(&c, encoder, nullptr); error < 0) {
    s.Fail("cannot open the H.264 encoder: " + ErrorText(error));
  }

  s.stream = avformat_new_stream(s.format, nullptr);
  if (s.stream == nullptr) s.Fail("out of memory");
  s.stream->time_base = c.time_base;
  s.stream->avg_frame_rate = frame_rate;
  if (avcodec_parameters_from_context(s.stream->codecpar, &c) < 0) s.Fail("out of memory");

  if (const int error = avio_open(&s.format->pb, s.temporary.c_str(), AVIO_FLAG_WRITE); error < 0) {
    s.Fail("cannot write: " + ErrorText(error));
  }
  AVDictionary* options = nullptr;
  av_dict_set(&options, "movflags", "+faststart", 0);  // the index first: plays while loading
  const int header = avformat_write_header(s.format, &options);
  av_dict_free(&options);
  if (header < 0) s.Fail("cannot write: " + ErrorText(header));

  s.yuv->format = c.pix_fmt;
  s.yuv->width = width;
  s.yuv->height = height;
  if (const int error = av_frame_get_buffer(s.yuv.get(), 0); error < 0) {
    s.Fail("cannot allocate a frame: " + ErrorText(error));
  }
  s.convert.reset(sws_getContext(width, height, AV_PIX_FMT_RGB24, width, height, AV_PIX_FMT_YUV420P,
                                 SWS_BILINEAR, nullptr, nullptr, nullptr));
  if (!s.convert) s.Fail("cannot convert RGB to yuv420p");
}

VideoWriter::~VideoWriter() = default;

void VideoWriter::Write(const Image& frame) {
  State& s = *state_;
  if (s.finished) s.Fail("frame written after Finish");
  if (frame.width != s.width || frame.height != s.height ||
      frame.rgb.size() != static_cast<std::size_t>(s.width) * s.height * 3) {
    s.Fail(fmt::format("frame of {}x{} in a video of {}x{}", frame.width, frame.height, s.width,
                       s.height));
  }
  // The encoder may still hold the previous frame's buffer.
  if (const int error = av_frame_make_writable(s.yuv.get()); error < 0) {
    s.Fail("cannot encode: " + ErrorText(error));
  }
  const std::uint8_t* planes[4] = {frame.rgb.data(), nullptr, nullptr, nullptr};
  const int strides[4] = {s.width * 3, 0, 0, 0};
  sws_scale(s.convert.get(), planes, strides, 0, s.height, s.yuv->data, s.yuv->linesize);
  s.yuv->pts = s.frames;
  if (const int error = avcodec_send_frame(s.codec.get(), s.yuv.get()); error < 0) {
    s.Fail("cannot encode: " + ErrorText(error));
  }
  ++s.frames;
  s.Drain();
}

void VideoWriter::Finish() {
  State& s = *state_;
  if (s.finished) return;
  if (s.frames == 0) s.Fail("no frames to write");
  if (const int error = avcodec_send_frame(s.codec.get(), nullptr); error < 0) {
    s.Fail("cannot encode: " + ErrorText(error));
  }
  s.Drain();
  if (const int error = av_write_trailer(s.format); error < 0) {
    s.Fail("cannot write: " + ErrorText(error));
  }
  if (const int error = avio_closep(&s.format->pb); error < 0) {
    s.Fail("cannot write: " + ErrorText(error));
  }
  std::error_code error;
  std::filesystem::rename(s.temporary, s.path, error);
  if (error) s.Fail("cannot write: " + error.message());
  s.finished = true;
}

int VideoWriter::frames() const { return state_->frames; }

double VideoWriter::fps() const { return state_->fps; }

const std::filesystem::path& VideoWriter::path() const { return state_->path; }

}  // namespace pettwin::sim
