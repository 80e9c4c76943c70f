// What the view draws to explain the simulation, beside the object and the haptic marks
// (no GL): each shape-matching group's goal positions, and the ground plane with the
// shadow it is drawn in (render/ground.hpp).
#pragma once

#include <vector>

#include "engine/mesh.hpp"
#include "engine/model.hpp"
#include "render/draw_list.hpp"

namespace oph::app {

/// Every group's goals g_i = R_G (x̄_i - c̄) + c (method.md section 1) for the particles at
/// `positions_m`, with c their group's mass-weighted centre and R_G the group's rotation of
/// the latest step (State::group_rotation): out.goals, and out.goal_links from each member
/// to its goal. A group whose particles sit where shape matching puts them has zero-length
/// links; a pressed one shows where each member is pulled.
void fill_group_goals(render::DrawList& out, const Model& model, const std::vector<Vec3>& positions_m,
                      const std::vector<Quat>& group_rotations);

/// The ground: the plane of the object's first upward plane collider, or else the bottom
/// of its rest bounds; a square of 1.5 rest diagonals about the bounds' centre with a grid
/// of the power of ten nearest a tenth of the object (1 cm on the bunny).
void fill_ground(render::DrawList& out, const Model& model, const Aabb& rest_bounds_m);

}  // namespace oph::app
