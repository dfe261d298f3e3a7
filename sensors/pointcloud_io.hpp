#pragma once
// Point-cloud files for lidar outputs: PCD v0.7 (ASCII or binary, as PCL's
// pcl::io::loadPCDFile reads it) and binary little-endian PLY.
//
//   const auto points = lidar_points(frame);
//   write_pcd(dir / "000042.pcd", points, /*binary=*/true);
//   write_ply_points(dir / "000042.ply", points);
//
// Every point is one record of seven fields, in this order, packed without
// padding (23 bytes in binary files):
//
// | field     | PCD SIZE TYPE | PLY type | from LidarPoint                      |
// |-----------|---------------|----------|--------------------------------------|
// | x y z     | 4 F           | float    | sensor frame, metres                 |
// | intensity | 4 F           | float    | relative (1: the whole beam back)    |
// | ring      | 2 U           | ushort   | channel (uint16, as Velodyne drivers)|
// | time      | 4 F           | float    | seconds after the frame's start      |
// | return    | 1 U           | uchar    | return index (0 strongest/first)     |
//
// PCD header written (n points, one row: an unorganized cloud):
//
//   # .PCD v0.7 - Point Cloud Data file format
//   VERSION 0.7
//   FIELDS x y z intensity ring time return
//   SIZE 4 4 4 4 2 4 1
//   TYPE F F F F U F U
//   COUNT 1 1 1 1 1 1 1
//   WIDTH n
//   HEIGHT 1
//   VIEWPOINT 0 0 0 1 0 0 0
//   POINTS n
//   DATA ascii | binary
//
// ASCII data: one line per point, floats with 9 significant digits (they read
// back bit for bit), integers in decimal. Binary data: n packed records,
// little-endian, right after the header's last newline. No timestamps or
// other varying metadata are written: the same points give the same bytes.
//
// Every failure (cannot open or write, a ring above 65535 or a return index
// above 255, a file not in the layout above) throws sensorcl::Error with the
// file's path as where().
#include <cstddef>
#include <filesystem>
#include <vector>

#include "sensorcl/sensors/lidar.hpp"

namespace sensorcl {

// Bytes of one packed point record in binary PCD and PLY files.
constexpr size_t kPointRecordBytes = 4 + 4 + 4 + 4 + 2 + 4 + 1;

// Writes `points` as PCD v0.7 (layout above). Overwrites the file.
void write_pcd(const std::filesystem::path& path, const std::vector<LidarPoint>& points, bool binary);

// Writes `points` as a binary little-endian PLY with one element "vertex" of
// properties float x, y, z, intensity, ushort ring, float time, uchar return.
void write_ply_points(const std::filesystem::path& path, const std::vector<LidarPoint>& points);

// Reads a PCD file in the layout write_pcd writes (DATA ascii or binary;
// comment lines and a WIDTH x HEIGHT organisation are accepted). Any other
// fields, sizes, types, counts or DATA kinds (binary_compressed) throw.
std::vector<LidarPoint> read_pcd(const std::filesystem::path& path);

}  // namespace sensorcl
