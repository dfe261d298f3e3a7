/* Writes sizeof and offsetof of every shared struct, in the order of
 * SCL_LAYOUT_STRUCTS then SCL_LAYOUT_FIELDS, so the host can compare. */
#include "scene_types.h"

#define SCL_PROBE_SIZE(S) out[i++] = (uint)sizeof(S);
#define SCL_PROBE_FIELD(S, f) out[i++] = (uint)__builtin_offsetof(S, f);

kernel void layout_probe(global uint* out) {
  if (get_global_id(0) != 0) return;
  int i = 0;
  SCL_LAYOUT_STRUCTS(SCL_PROBE_SIZE)
  SCL_LAYOUT_FIELDS(SCL_PROBE_FIELD)
}
