#pragma once

// What FFmpeg's own demuxer makes of a video file: the tests check MP4s with it.

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
}

#include <filesystem>
#include <string>

namespace pettwin::testing {

struct VideoProbe {
  bool opened = false;
  std::string format;  // e.g. "mov,mp4,m4a,3gp,3g2,mj2"
  AVCodecID codec = AV_CODEC_ID_NONE;
  int width = 0;
  int height = 0;
  std::int64_t stream_frames = 0;  // as the container's index says
  int packets = 0;                 // video packets actually read
  double duration_s = 0;
  double fps = 0;
};

inline VideoProbe ProbeVideo(const std::filesystem::path& path) {
  VideoProbe probe;
  AVFormatContext* format = nullptr;
  if (avformat_open_input(&format, path.c_str(), nullptr, nullptr) < 0) return probe;
  if (avformat_find_stream_info(format, nullptr) >= 0) {
    const int index = av_find_best_stream(format, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
    if (index >= 0) {
      const AVStream* stream = format->streams[index];
      probe.opened = true;
      probe.format = format->iformat->name;
      probe.codec = stream->codecpar->codec_id;
      probe.width = stream->codecpar->width;
      probe.height = stream->codecpar->height;
      probe.stream_frames = stream->nb_frames;
      probe.duration_s = static_cast<double>(stream->duration) * av_q2d(stream->time_base);
      probe.fps = av_q2d(stream->avg_frame_rate);
      AVPacket* packet = av_packet_alloc();
      while (av_read_frame(format, packet) >= 0) {
        if (packet->stream_index == index) ++probe.packets;
        av_packet_unref(packet);
      }
      av_packet_free(&packet);
    }
  }
  avformat_close_input(&format);
  return probe;
}

}  // namespace pettwin::testing
