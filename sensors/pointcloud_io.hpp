#pragma once
// Point-cloud files for lidar outputs: PCD v0.7 (ASCII or binary, as PCL's
// pcl::io::loadPCDFile reads it) and PLY, written in SensorCL's layout and
// read back in that layout or in the common layouts other tools write.
//
//   const auto points = lidar_points(frame);
//   write_pcd(dir / "000042.pcd", points, /*binary=*/true);
//   write_ply_points(dir / "000042.ply", points);
//   const auto back = read_pcd(dir / "000042.pcd");
//
// Written layout: every point is one record of nine fields, in this order,
// packed without padding (31 bytes in binary files):
//
// | field     | PCD SIZE TYPE | PLY type | from LidarPoint                          |
// |-----------|---------------|----------|------------------------------------------|
// | x y z     | 4 F           | float    | sensor frame, metres                     |
// | intensity | 4 F           | float    | relative (1: the whole beam back)        |
// | ring      | 2 U           | ushort   | channel (uint16, as Velodyne drivers)    |
// | time      | 4 F           | float    | seconds after the frame's start          |
// | return    | 1 U           | uchar    | return index (0 strongest/first)         |
// | instance  | 4 U           | uint     | Scene instance index of the surface hit  |
// | class     | 4 U           | uint     | that instance's class_id                 |
//
// instance and class are 4294967295 (kNoLidarId) where the points carry no
// ids. Files written before 0.2 have the first seven fields only (23 bytes).
//
// PCD header written (n points, one row: an unorganized cloud):
//
//   # .PCD v0.7 - Point Cloud Data file format
//   VERSION 0.7
//   FIELDS x y z intensity ring time return instance class
//   SIZE 4 4 4 4 2 4 1 4 4
//   TYPE F F F F U F U U U
//   COUNT 1 1 1 1 1 1 1 1 1
//   WIDTH n
//   HEIGHT 1
//   VIEWPOINT 0 0 0 1 0 0 0
//   POINTS n
//   DATA ascii | binary
//
// ASCII data: one line per point, floats with 9 significant digits (they read
// back bit for bit), integers in decimal. Binary data: n packed records,
// little-endian, right after the header's last newline. PLY: binary
// little-endian, one element "vertex" with the nine fields as properties, in
// the same order, with the same records. No timestamps or other varying
// metadata are written: the same points give the same bytes.
//
// Reading (read_pcd, read_ply_points): any fields in any order, each field
// read by its name:
//   x y z                   required (else Error); float fields: PCD F 4/8,
//   intensity, time         or any integer type (converted); PLY float,
//                           double or any integer type
//   ring, return,           any integer type, or a float holding a whole
//   instance, class         number; 0 .. 2^32 - 1 (instance and class: -1
//                           reads as kNoLidarId)
// Fields of other names (rgb, normal_x, "_" padding, ...) are skipped, COUNT
// > 1 included. A field missing from the file takes its default:
//   intensity 0, ring 0, time 0, return 0, instance and class kNoLidarId.
// So SensorCL's old 7-field files, "x y z", "x y z intensity" (F 4) and the
// Velodyne/Ouster-style "x y z intensity ring time" (ring U 2, time F 4)
// all read. PCD: DATA ascii or binary (binary_compressed is refused), comment
// lines, VERSION 0.7 or .7, a WIDTH x HEIGHT organisation (points row by
// row). PLY: format ascii, binary_little_endian or binary_big_endian; the
// vertex element must be the first element with data, list properties in it
// are refused, later elements (faces) are ignored.
//
// Every failure (cannot open or write, a ring above 65535 or a return index
// above 255 on writing, a malformed or truncated file, a value a field cannot
// hold) throws sensorcl::Error with the file's path (and for text, the line)
// as where().
#include <cstddef>
#include <filesystem>
#include <vector>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/sensors/lidar.hpp"

namespace sensorcl {

// Bytes of one packed point record in the binary PCD and PLY files written.
constexpr size_t kPointRecordBytes = 4 + 4 + 4 + 4 + 2 + 4 + 1 + 4 + 4;

// Writes `points` as PCD v0.7 (layout above). Overwrites the file.
SENSORCL_API void write_pcd(const std::filesystem::path& path, const std::vector<LidarPoint>& points, bool binary);

// Writes `points` as a binary little-endian PLY with one element "vertex" of
// properties float x, y, z, intensity, ushort ring, float time, uchar return,
// uint instance, uint class.
SENSORCL_API void write_ply_points(const std::filesystem::path& path, const std::vector<LidarPoint>& points);

// Reads a PCD file of any field layout (see "Reading" above).
SENSORCL_API std::vector<LidarPoint> read_pcd(const std::filesystem::path& path);

// Reads the vertices of a PLY file as points (see "Reading" above).
SENSORCL_API std::vector<LidarPoint> read_ply_points(const std::filesystem::path& path);

}  // namespace sensorcl
