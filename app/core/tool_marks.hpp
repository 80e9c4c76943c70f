// A 6-DOF tool in the draw list (issue 17): its parts placed at a pose, as render capsules.
// GUI-free: the window, the offscreen snapshot and the tests share it.
#pragma once

#include <vector>

#include "engine/math.hpp"
#include "haptics/tool/tool.hpp"
#include "render/draw_list.hpp"

namespace oph::app {

/// `tool`'s parts held at the grip pose (position grip_m, orientation q: a part point a in the
/// grip's frame is at grip_m + R(q) a in the scene), into `out` (resized: no allocation once it
/// has held as many). A 3-DOF tool (the built-in sphere) gives none.
void place_tool(std::vector<render::Capsule>& out, const haptics::ToolDesc& tool, const Vec3& grip_m, const Quat& q);

/// Both of a tool's poses into `list`: at the proxy's (tool_at_proxy) and the device's
/// (tool_at_device). A 3-DOF tool clears both.
void fill_tool_marks(render::DrawList& list, const haptics::ToolDesc& tool, const Vec3& proxy_m,
                     const Quat& proxy_q, const Vec3& device_m, const Quat& device_q);

}  // namespace oph::app
