#include "app/core/tool_marks.hpp"

namespace oph::app {

namespace {

render::F3 f3(const Vec3& v) { return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())}; }

}  // namespace

void place_tool(std::vector<render::Capsule>& out, const haptics::ToolDesc& tool, const Vec3& grip_m, const Quat& q) {
    if (tool.three_dof()) {
        out.clear();
        return;
    }
    // a non-finite or zero orientation (never from a session) draws the calibration pose
    const Quat unit = q.coeffs().allFinite() && q.norm() > 0.0 ? q.normalized() : Quat::Identity();
    const Mat3 r = unit.toRotationMatrix();
    out.resize(tool.parts.size());
    for (std::size_t i = 0; i < tool.parts.size(); ++i) {
        const haptics::ToolPart& part = tool.parts[i];
        out[i].a_m = f3(grip_m + r * part.a_m);
        out[i].b_m = f3(grip_m + r * part.b_m);
        out[i].radius_m = static_cast<float>(part.radius_m);
    }
}

void fill_tool_marks(render::DrawList& list, const haptics::ToolDesc& tool, const Vec3& proxy_m,
                     const Quat& proxy_q, const Vec3& device_m, const Quat& device_q) {
    place_tool(list.tool_at_proxy, tool, proxy_m, proxy_q);
    place_tool(list.tool_at_device, tool, device_m, device_q);
}

}  // namespace oph::app
