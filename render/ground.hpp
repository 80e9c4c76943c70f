// The ground plane under the object (DrawList::has_ground): a square with a grid, fading at
// its edges, in the object's soft shadow: the surface's footprint along a light nearly
// overhead (leaning as the shading's key light does) into a 512² coverage texture, blurred by
// its mipmaps:
// a dark core (the footprint averaged over kSoftReach / 2 of the half side) under a faint
// skirt (over 1.4 kSoftReach). A part higher up casts its shadow farther from its foot; with
// the proxy's drop line it tells where the grip is over the object and how high.
#pragma once

#include "render/draw_list.hpp"

namespace oph::render {

class GroundPass {
public:
    GroundPass();  ///< needs a current GL 3.3 core context; throws as link_program does
    ~GroundPass();
    GroundPass(const GroundPass&) = delete;
    GroundPass& operator=(const GroundPass&) = delete;
    /// Renders list's footprint (restoring the bound framebuffer and the viewport), then
    /// draws the ground with `view_projection` (column-major 4x4), blended.
    void draw(const DrawList& list, const float* view_projection);

    static constexpr int kFootprintPx = 512;
    static constexpr float kSoftReach = 0.22f;  ///< the skirt's reach, in half sides of the square

private:
    void render_footprint(const DrawList& list, const float* light_view_projection);
    unsigned program_ = 0, vao_ = 0, vbo_ = 0;
    unsigned cover_program_ = 0, cover_vao_ = 0, cover_vbo_ = 0, cover_ebo_ = 0;
    unsigned fbo_ = 0, footprint_ = 0;
    int view_projection_ = -1, light_vp_ = -1, map_ = -1, soft_lod_ = -1, grid_ = -1, center_ = -1, half_ = -1;
    int cover_light_vp_ = -1, cover_color_ = -1;
};

}  // namespace oph::render
