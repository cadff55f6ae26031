#include "pettwin/sim/image.h"

#include <cstring>

#include "src/ffmpeg.h"

namespace pettwin::sim {
namespace {

using ffmpeg::CodecContextPtr;
using ffmpeg::ErrorText;
using ffmpeg::FramePtr;
using ffmpeg::PacketPtr;

CodecContextPtr OpenPngCodec(const AVCodec* codec, const Image* size) {
  ffmpeg::QuietLogs();
  if (codec == nullptr) throw ImageError("libavcodec has no PNG codec");
  CodecContextPtr context(avcodec_alloc_context3(codec));
  if (!context) throw ImageError("PNG: out of memory");
  if (size != nullptr) {
    context->width = size->width;
    context->height = size->height;
    context->pix_fmt = AV_PIX_FMT_RGB24;
    context->time_base = {1, 1};
  }
  if (const int error = avcodec_open2(context.get(), codec, nullptr); error < 0) {
    throw ImageError("PNG: cannot open the codec: " + ErrorText(error));
  }
  return context;
}

}  // namespace

std::string EncodePng(const Image& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() != static_cast<std::size_t>(image.width) * image.height * 3) {
    throw ImageError("PNG: the image is not width x height RGB pixels");
  }
  const CodecContextPtr context = OpenPngCodec(avcodec_find_encoder(AV_CODEC_ID_PNG), &image);
  const FramePtr frame(av_frame_alloc());
  const PacketPtr packet(av_packet_alloc());
  if (!frame || !packet) throw ImageError("PNG: out of memory");
  frame->format = AV_PIX_FMT_RGB24;
  frame->width = image.width;
  frame->height = image.height;
  if (const int error = av_frame_get_buffer(frame.get(), 0); error < 0) {
    throw ImageError("PNG: " + ErrorText(error));
  }
  const std::size_t row = static_cast<std::size_t>(image.width) * 3;
  for (int y = 0; y < image.height; ++y) {
    std::memcpy(frame->data[0] + static_cast<std::ptrdiff_t>(y) * frame->linesize[0],
                image.rgb.data() + y * row, row);
  }
  frame->pts = 0;
  int error = avcodec_send_frame(context.get(), frame.get());
  if (error >= 0) error = avcodec_send_frame(context.get(), nullptr);
  if (error < 0) throw ImageError("PNG: cannot encode: " + ErrorText(error));
  std::string png;
  while ((error = avcodec_receive_packet(context.get(), packet.get())) == 0) {
    png.append(reinterpret_cast<const char*>(packet->data), static_cast<std::size_t>(packet->size));
    av_packet_unref(packet.get());
  }
  if (error != AVERROR_EOF) throw ImageError("PNG: cannot encode: " + ErrorText(error));
  return png;
}

Image DecodePng(const std::string& png, const std::string& name) {
  const CodecContextPtr context = OpenPngCodec(avcodec_find_decoder(AV_CODEC_ID_PNG), nullptr);
  const FramePtr frame(av_frame_alloc());
  const PacketPtr packet(av_packet_alloc());
  if (!frame || !packet) throw ImageError(name + ": out of memory");
  // The decoder may read a little past the end of its input.
  std::vector<std::uint8_t> bytes(png.size() + AV_INPUT_BUFFER_PADDING_SIZE, 0);
  std::memcpy(bytes.data(), png.data(), png.size());
  packet->data = bytes.data();
  packet->size = static_cast<int>(png.size());
  int error = avcodec_send_packet(context.get(), packet.get());
  if (error >= 0) error = avcodec_receive_frame(context.get(), frame.get());
  if (error < 0) throw ImageError(name + ": not a PNG image: " + ErrorText(error));

  Image image;
  image.width = frame->width;
  image.height = frame->height;
  image.rgb.resize(static_cast<std::size_t>(image.width) * image.height * 3);
  // Whatever the file's pixel format (grey, RGBA, 16 bit), RGB24 out.
  const ffmpeg::SwsPtr convert(sws_getContext(
      frame->width, frame->height, static_cast<AVPixelFormat>(frame->format), image.width,
      image.height, AV_PIX_FMT_RGB24, SWS_POINT, nullptr, nullptr, nullptr));
  if (!convert) throw ImageError(name + ": unsupported PNG pixel format");
  std::uint8_t* planes[4] = {image.rgb.data(), nullptr, nullptr, nullptr};
  int strides[4] = {image.width * 3, 0, 0, 0};
  sws_scale(convert.get(), frame->data, frame->linesize, 0, frame->height, planes, strides);
  return image;
}

}  // namespace pettwin::sim
