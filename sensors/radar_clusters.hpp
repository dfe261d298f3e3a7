#pragma once
/* RadarClusters - a host filter that groups a radar frame's detections into
 * objects by DBSCAN (Ester et al., KDD 1996), as radar trackers do before
 * association. Scenario filter type "radar_clusters".
 *
 * | parameter       | unit | default | meaning                                              |
 * |-----------------|------|---------|------------------------------------------------------|
 * | eps             | m    | 2.0     | neighbourhood radius                                  |
 * | min_points      | -    | 2       | detections (itself included) within eps of a core one |
 * | velocity_weight | s    | 0.5     | a radial-velocity gap of 1 m/s counts as this many m  |
 *
 * Two detections are neighbours when
 *   sqrt(|p_a - p_b|^2 + (velocity_weight (v_a - v_b))^2) <= eps,
 * p the sensor-frame position, v the radial velocity, so a car and the
 * parked one beside it split when their speeds differ. A detection with at
 * least min_points neighbours is a core point; a cluster is everything
 * reachable from a core point through core points, plus the border points
 * they reach. The rest is noise. Detections are visited in the frame's
 * order (bin by bin), so the result is deterministic; the cost is
 * quadratic in the detections (a few hundred per frame).
 *
 * Adds, beside "detections":
 *   "objects"          a list as long as "detections" of 10 floats: x, y, z
 *                      (members' mean, sensor frame), range and azimuth of
 *                      that mean, mean radial velocity, RCS (the members'
 *                      summed, dBsm), extent (farthest member from the mean,
 *                      m), members, valid (0 or 1); unit
 *                      "m,m,m,m,rad,m/s,dBsm,m,1,1"; valid objects first, in
 *                      the order of their first detection
 *   "cluster"          uint32 per detection: its object's index, kNoId for
 *                      noise and invalid elements
 *   "object_instance"  uint32 per object: the Scene instance most of its
 *                      members came from (ties: the lowest), kNoId if none
 * radar_objects() extracts the valid objects.
 */
#include <cstdint>
#include <vector>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/engine/filter.hpp"

namespace sensorcl {

// An object's floats in the "objects" channel, in this order.
enum RadarObjectField : uint32_t {
  kObjectX, kObjectY, kObjectZ, kObjectRange, kObjectAzimuth, kObjectVelocity, kObjectRcs, kObjectExtent,
  kObjectMembers, kObjectValid, kRadarObjectFloats
};

struct SENSORCL_API RadarClusterParams {
  double eps = 2.0;
  uint32_t min_points = 2;
  double velocity_weight = 0.5;
};

class SENSORCL_API RadarClusters : public HostFilter {
public:
  // Throws sensorcl::Error for eps <= 0, min_points 0 or a negative weight.
  explicit RadarClusters(RadarClusterParams params = {});
  std::string name() const override { return "radar clusters"; }
  // Throws sensorcl::Error for a frame without a radar "detections" channel.
  void apply(Frame& frame, const FilterContext& ctx) override;
  const RadarClusterParams& params() const { return params_; }

private:
  RadarClusterParams params_;
};

struct SENSORCL_API RadarObject {
  float x, y, z, range, azimuth, radial_velocity, rcs_dbsm, extent;
  uint32_t members;
  uint32_t instance = kNoId;
};
// The frame's valid objects. Throws sensorcl::Error for a frame the filter
// did not run on (no "objects" channel of 10 floats per element).
SENSORCL_API std::vector<RadarObject> radar_objects(const Frame& frame);

}  // namespace sensorcl
