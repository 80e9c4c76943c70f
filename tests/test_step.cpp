// The OP step against analytic cases and invariants (method.md section 1).
#include <gtest/gtest.h>

#include <random>

#include "tests/support/test_support.hpp"

namespace oph {
namespace {

using test::plain_object;
using test::shape_error;
using test::Sim;

TEST(StepRest, RestStaysRestForTenThousandSteps) {
    for (const char* scene : {"paper-box", "bunny"}) {
        Sim sim(plain_object(scene));
        sim.run(10000);
        double worst = 0.0;
        for (int i = 0; i < sim.model.num_particles(); ++i)
            worst = std::max(worst, (sim.state.position_m[i] - sim.model.rest_position_m[i]).norm());
        EXPECT_LT(worst, 1e-9) << scene;
    }
}

TEST(StepRigid, TranslatedAndRotatedRestStaysExactlyThere) {
    Sim sim(plain_object("paper-box"));
    const Mat3 R0 = Eigen::AngleAxisd(1.1, Vec3(0.3, 1.0, -0.4).normalized()).toRotationMatrix();
    const Vec3 t0(0.05, -0.02, 0.3);
    const Vec3 v0(0.2, -0.1, 0.05);  // m/s, uniform translation
    for (int i = 0; i < sim.model.num_particles(); ++i) {
        sim.state.position_m[i] = R0 * sim.model.rest_position_m[i] + t0;
        sim.state.orientation[i] = Quat(R0) * sim.model.rest_orientation[i];
        sim.state.velocity_mps[i] = v0;
    }
    reset_group_rotations(sim.model, sim.state);
    sim.run(200);
    const double T = sim.state.time_s;
    for (int i = 0; i < sim.model.num_particles(); ++i)
        EXPECT_LT((sim.state.position_m[i] - (R0 * sim.model.rest_position_m[i] + t0 + v0 * T)).norm(), 1e-12);
    blend(sim.model, sim.state, sim.surface);
    for (int v = 0; v < sim.model.num_vertices(); ++v) {
        const Vec3 expect = R0 * sim.model.rest_surface.positions[v] + t0 + v0 * T;
        EXPECT_LT((sim.surface.positions_m[v] - expect).norm(), 1e-12);
        EXPECT_LT((sim.surface.normals[v] - R0 * sim.model.rest_surface.normals[v]).norm(), 1e-9);
    }
}

TEST(StepRigid, SpinningObjectStaysRigidAndBlendFollows) {
    ObjectDesc d = plain_object("bunny");
    d.solver.stiffness = 1.0;  // a softer object really stretches as it spins
    Sim sim(d);
    const Vec3 w(0.0, 3.0, 1.0);  // rad/s: |w| h = 0.03 rad per step
    const Vec3 c = test::center_of_mass(sim.model, sim.state.position_m);
    for (int i = 0; i < sim.model.num_particles(); ++i) {
        sim.state.velocity_mps[i] = w.cross(sim.state.position_m[i] - c);
        sim.state.angular_velocity[i] = w;
    }
    const double L = sim.model.characteristic_length_m;
    double worst = 0.0;
    for (int s = 0; s < 100; ++s) {
        sim.run(1);
        worst = std::max(worst, shape_error(sim.model, sim.state));
    }
    // PBD's straight-line prediction leaves O((h|w|)²) of non-rigid error per step
    EXPECT_LT(worst / L, 1e-3);
    // it turned: about |w| t = 3.16 rad over 1 s (less by PBD's known rotational damping)
    const test::RigidFit f = test::rigid_fit(sim.model.rest_position_m, sim.state.position_m, sim.model.mass_kg);
    const double turned = Eigen::AngleAxisd(f.R).angle();
    EXPECT_GT(turned, 0.5) << "a rigid rotation must not be lost";
    // blended vertices equal the rigidly moved rest mesh, to the particles' shape error
    blend(sim.model, sim.state, sim.surface);
    double vertex_err = 0.0;
    for (int v = 0; v < sim.model.num_vertices(); ++v)
        vertex_err = std::max(vertex_err,
                              (sim.surface.positions_m[v] - (f.R * sim.model.rest_surface.positions[v] + f.t)).norm());
    EXPECT_LT(vertex_err / L, 5e-3);
}

double steps_to_recover(double stiffness, double fraction, int max_steps, double* final_error) {
    ObjectDesc d = plain_object("paper-box");
    d.solver.stiffness = stiffness;
    Sim sim(d);
    test::squash_y(sim.model, sim.state, 0.6);
    const double e0 = shape_error(sim.model, sim.state);
    int reached = -1;
    for (int s = 1; s <= max_steps; ++s) {
        sim.run(1);
        if (reached < 0 && shape_error(sim.model, sim.state) < fraction * e0) reached = s;
    }
    *final_error = shape_error(sim.model, sim.state) / e0;
    return reached < 0 ? 1e9 : reached;
}

TEST(StepRecovery, DeformedObjectReturnsToRestFasterWhenStiffer) {
    double e_soft = 0, e_mid = 0, e_stiff = 0;
    const double soft = steps_to_recover(0.1, 0.05, 3000, &e_soft);
    const double mid = steps_to_recover(0.4, 0.05, 3000, &e_mid);
    const double stiff = steps_to_recover(0.9, 0.05, 3000, &e_stiff);
    EXPECT_LT(e_stiff, 1e-3);
    EXPECT_LT(e_mid, 1e-2);
    EXPECT_LT(e_soft, 5e-2);
    EXPECT_LT(stiff, mid);
    EXPECT_LT(mid, soft);
}

TEST(StepMomentum, LinearMomentumIsConservedToRoundOff) {
    Sim sim(plain_object("bunny"));
    std::mt19937_64 rng(11);
    std::normal_distribution<double> n(0.0, 1.0);
    const double L = sim.model.characteristic_length_m;
    double speed_scale = 0.0;
    for (int i = 0; i < sim.model.num_particles(); ++i) {
        sim.state.position_m[i] += 0.05 * L * Vec3(n(rng), n(rng), n(rng));
        sim.state.velocity_mps[i] = 0.3 * Vec3(n(rng), n(rng), n(rng));
        sim.state.angular_velocity[i] = 2.0 * Vec3(n(rng), n(rng), n(rng));
        speed_scale += sim.model.mass_kg[i] * sim.state.velocity_mps[i].norm();
    }
    const Vec3 P0 = linear_momentum(sim.model, sim.state);
    const Vec3 c0 = test::center_of_mass(sim.model, sim.state.position_m);
    sim.run(1000);
    EXPECT_LT((linear_momentum(sim.model, sim.state) - P0).norm(), 1e-12 * speed_scale);
    // and the centre of mass moves uniformly
    const Vec3 c1 = test::center_of_mass(sim.model, sim.state.position_m);
    EXPECT_LT((c1 - (c0 + P0 / sim.model.total_mass_kg * sim.state.time_s)).norm(), 1e-10 * L);
}

TEST(StepMomentum, AngularMomentumOfAFreeSpinDecaysOnlyAtSecondOrder) {
    // PBD's projection is torque-free, but its straight-line prediction shortens each
    // step's arc: angular momentum is lost at O((h |w|)²) per step. Measure the order.
    auto loss = [](double dt) {
        ObjectDesc d = plain_object("paper-box");
        d.solver.dt_s = dt;
        d.solver.stiffness = 1.0;
        Sim sim(d);
        const Vec3 w(0.0, 0.0, 4.0);
        const Vec3 c = test::center_of_mass(sim.model, sim.state.position_m);
        for (int i = 0; i < sim.model.num_particles(); ++i) {
            sim.state.velocity_mps[i] = w.cross(sim.state.position_m[i] - c);
            sim.state.angular_velocity[i] = w;
        }
        const Vec3 L0 = angular_momentum(sim.model, sim.state) - c.cross(linear_momentum(sim.model, sim.state));
        sim.run(static_cast<int>(std::lround(0.5 / dt)));
        const Vec3 cn = test::center_of_mass(sim.model, sim.state.position_m);
        const Vec3 L1 = angular_momentum(sim.model, sim.state) - cn.cross(linear_momentum(sim.model, sim.state));
        return (L1 - L0).norm() / L0.norm();
    };
    const double coarse = loss(0.01), fine = loss(0.0025);
    EXPECT_GT(coarse, 0.0);
    EXPECT_LT(coarse, 0.1);  // about T |w|² h / 2 = 0.04 expected
    // over a fixed time, first order in dt overall: 4x smaller steps, >= 3x less loss
    EXPECT_GT(coarse / fine, 3.0);
}

TEST(StepDeterminism, SameInputsGiveBitIdenticalState) {
    auto run = [](std::uint64_t seed) {
        ObjectDesc d = builtin_scene("bunny").objects.at(0);
        d.placement.seed = seed;
        Sim sim(d);
        test::squash_y(sim.model, sim.state, 0.7);
        sim.run(1000);
        return state_hash(sim.state);
    };
    const std::uint64_t a = run(1), b = run(1), c = run(2);
    EXPECT_EQ(a, b);
    EXPECT_NE(a, c);
}

TEST(StepScale, TwoMillimetresAndOneMetreBehaveAlike) {
    // Same shape and density, 500x apart in size: deformation over size and recovery
    // must match. Any absolute threshold (in the rotation extraction, in the skip of
    // small rotations) would break this.
    auto history = [](double size) {
        ObjectDesc d = plain_object("paper-box");
        const double s = size / 0.02;
        transform_mesh(d.surface, s, Vec3::Zero());
        d.mass_kg = 0.008 * s * s * s;
        d.solver.stiffness = 0.3;
        Sim sim(d);
        test::squash_y(sim.model, sim.state, 0.5);
        // and a spin, so rotations are extracted
        const Vec3 c = test::center_of_mass(sim.model, sim.state.position_m);
        for (int i = 0; i < sim.model.num_particles(); ++i) {
            sim.state.velocity_mps[i] = Vec3(0, 1, 0).cross(sim.state.position_m[i] - c);
            sim.state.angular_velocity[i] = Vec3(0, 1, 0);
        }
        std::vector<double> h;
        for (int k = 0; k < 300; ++k) {
            sim.run(1);
            h.push_back(shape_error(sim.model, sim.state) / size);
        }
        return h;
    };
    const std::vector<double> small = history(0.002), big = history(1.0);
    ASSERT_GT(small.front(), 0.01);
    for (std::size_t k = 0; k < small.size(); ++k)
        EXPECT_NEAR(small[k], big[k], 1e-9 * (1.0 + big[k])) << "step " << k;
}

}  // namespace
}  // namespace oph
