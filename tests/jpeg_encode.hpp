#pragma once
// A JPEG file's bytes from 8-bit pixels (libjpeg-turbo, default quality), for
// tests and the fuzzers' seed corpus. libjpeg's own error handler exits the
// process on failure, which is acceptable for test inputs.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

// jpeglib.h needs FILE and size_t declared first.
#include <jpeglib.h>

namespace sensorcl::test {

inline std::string encode_jpeg(const std::vector<uint8_t>& pixels, uint32_t width, uint32_t height, int components) {
  jpeg_compress_struct cinfo;
  jpeg_error_mgr err;
  cinfo.err = jpeg_std_error(&err);
  jpeg_create_compress(&cinfo);
  unsigned char* mem = nullptr;
  unsigned long size = 0;
  jpeg_mem_dest(&cinfo, &mem, &size);
  cinfo.image_width = width;
  cinfo.image_height = height;
  cinfo.input_components = components;
  cinfo.in_color_space = components == 1 ? JCS_GRAYSCALE : JCS_RGB;
  jpeg_set_defaults(&cinfo);
  jpeg_start_compress(&cinfo, TRUE);
  std::vector<uint8_t> row_copy;
  while (cinfo.next_scanline < cinfo.image_height) {
    const uint8_t* row = pixels.data() + size_t(cinfo.next_scanline) * width * components;
    row_copy.assign(row, row + size_t(width) * components);
    JSAMPROW rows[] = {row_copy.data()};
    jpeg_write_scanlines(&cinfo, rows, 1);
  }
  jpeg_finish_compress(&cinfo);
  jpeg_destroy_compress(&cinfo);
  std::string bytes(reinterpret_cast<const char*>(mem), size);
  std::free(mem);
  return bytes;
}

}  // namespace sensorcl::test
