// SPIDAR-G6 model: frame files, calibration, pose from lengths and counts, wrench to tensions.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "engine/scenes.hpp"
#include "haptics/devices/spidar/spidar_frame.hpp"
#include "haptics/devices/spidar/spidar_pose.hpp"
#include "haptics/devices/spidar/spidar_sim.hpp"
#include "haptics/devices/spidar/spidar_tension.hpp"

namespace oph::haptics {
namespace {

namespace fs = std::filesystem;
using Mat8 = Eigen::Matrix<double, kSpidarMotors, kSpidarMotors>;

std::string write_temp(const std::string& name, const std::string& text) {
    const fs::path p = fs::temp_directory_path() / ("oph_spidar_" + std::to_string(::getpid()) + "_" + name + ".toml");
    std::ofstream(p) << text;
    return p.string();
}

std::string error_of(const std::string& path) {
    try {
        load_spidar_frame_file(path);
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}

// ---- frames -----------------------------------------------------------------------------

TEST(SpidarFrame, ShippedFramesLoadWithThePublishedNumbers) {
    EXPECT_EQ(shipped_spidar_frames(), (std::vector<std::string>{"X3", "X4", "X5"}));
    const SpidarFrame x3 = find_spidar_frame("X3");
    EXPECT_DOUBLE_EQ(x3.tension_min_N, 0.3);
    EXPECT_DOUBLE_EQ(x3.tension_max_N, 20.0);
    const Aabb b3 = x3.box_m();
    EXPECT_NEAR(b3.size().x(), 0.12, 1e-12);
    EXPECT_NEAR(b3.size().y(), 0.152, 1e-12);
    EXPECT_NEAR(b3.size().z(), 0.12, 1e-12);
    EXPECT_NEAR(grip_radius_m(x3), 0.0225, 1e-12);
    EXPECT_DOUBLE_EQ(x3.motors[3].metres_per_count, 1.66555e-5);
    EXPECT_DOUBLE_EQ(x3.motors[3].volts_per_newton, 0.3653);

    const SpidarFrame x4 = find_spidar_frame("X4");
    EXPECT_NEAR(x4.box_m().size().y(), 0.190, 1e-12);
    EXPECT_DOUBLE_EQ(x4.tension_min_N, 0.2);
    EXPECT_DOUBLE_EQ(x4.motors[0].metres_per_count, 3.485e-5);
    EXPECT_DOUBLE_EQ(x4.motors[0].volts_per_newton, 0.08);

    // X5R signs (spidar-uart.md section 6)
    const SpidarFrame x5 = find_spidar_frame("X5");
    EXPECT_NEAR(x5.box_m().size().x(), 0.155, 1e-12);
    EXPECT_NEAR(x5.box_m().size().y(), 0.147, 1e-12);
    EXPECT_NEAR(grip_radius_m(x5), 0.015, 1e-12);
    EXPECT_DOUBLE_EQ(x5.tension_max_N, 6.0);
    for (int i = 0; i < kSpidarMotors; ++i) {
        const SpidarMotor& m = x5.motors[static_cast<std::size_t>(i)];
        EXPECT_DOUBLE_EQ(m.metres_per_count, i % 2 == 0 ? -2.25e-5 : 2.25e-5) << "motor " << i;
        EXPECT_DOUBLE_EQ(m.volts_per_newton, i % 2 == 0 ? 0.091 : -0.091) << "motor " << i;
        // 6 N at 0.091 V/N is 0.546 V, inside the B5M's 0.825 V (100 % duty)
        EXPECT_NEAR(x5.max_volts(i), 0.546, 1e-12);
    }
}

TEST(SpidarFrame, EveryShippedFrameHoldsTheGripInForceClosureAtTheCentre) {
    // a strictly positive tension vector in the null space of W: the strings can be kept taut
    // with zero net wrench, so every wrench direction is reachable
    for (const std::string& name : shipped_spidar_frames()) {
        const SpidarFrame f = find_spidar_frame(name);
        StructureMatrix w;
        structure_matrix(f, SpidarPose{}, w);
        Eigen::JacobiSVD<Eigen::Matrix<double, 6, 8>> svd(w, Eigen::ComputeFullV);
        EXPECT_GT(svd.singularValues()[5], 1e-3) << name << ": W must have rank 6";
        const TensionResult r = solve_tensions(w, Vec3::Zero(), Vec3::Zero(), f.tension_min_N, f.tension_max_N,
                                               Tensions::Constant(f.tension_min_N), TensionSettings{}, grip_radius_m(f));
        EXPECT_TRUE(r.feasible) << name << ": zero wrench with every string taut";
        EXPECT_GE(r.tension_N.minCoeff(), f.tension_min_N - 1e-12);
    }
}

// X5's file with every grip point moved to `point`.
std::string x5_with_grip_points(const std::string& point) {
    std::ifstream in(find_spidar_frame("X5").source_path);
    std::stringstream text;
    text << in.rdbuf();
    return std::regex_replace(text.str(), std::regex(R"(grip_point_m = \[[^\]]*\])"), "grip_point_m = " + point);
}

TEST(SpidarFrame, DegenerateGripsAreRefusedNamingTheFile) {
    // every string tied to the grip centre: no torque at all
    const std::string centre = write_temp("grip_at_centre", x5_with_grip_points("[0.0, 0.0, 0.0]"));
    const std::string e1 = error_of(centre);
    EXPECT_NE(e1.find(centre + ": every grip_point_m is within 1 mm of the grip centre"), std::string::npos) << e1;
    // every string tied to one point off the centre: W = [I; [a]x] U has rank 3
    const std::string point = write_temp("grip_one_point", x5_with_grip_points("[0.01, 0.0, 0.0]"));
    const std::string e2 = error_of(point);
    EXPECT_NE(e2.find(point + ": the structure matrix W at the centre pose has rank 3 (needs 6)"), std::string::npos)
        << e2;
    // a grip point beyond the motors' box
    const std::string outside = write_temp("grip_outside", x5_with_grip_points("[0.0, 0.2, 0.0]"));
    EXPECT_NE(error_of(outside).find(outside + ": a grip point lies outside the box of the motors"), std::string::npos)
        << error_of(outside);
    // and the shipped X5 itself passes
    EXPECT_EQ(validate(find_spidar_frame("X5")), "");
}

TEST(SpidarFrame, AUserFrameFileLoads) {
    std::string text = "[frame]\nname = \"mine\"\ntension_min_N = 0.5\ntension_max_N = 10\n";
    const SpidarFrame x3 = find_spidar_frame("X3");
    for (const SpidarMotor& m : x3.motors) {
        char buf[400];
        std::snprintf(buf, sizeof buf,
                      "[[motor]]\nposition_m = [%.17g, %.17g, %.17g]\ngrip_point_m = [%.17g, %.17g, %.17g]\n"
                      "metres_per_count = 2e-5\nvolts_per_newton = -0.2\n",
                      m.position_m.x(), m.position_m.y(), m.position_m.z(), m.grip_point_m.x(), m.grip_point_m.y(),
                      m.grip_point_m.z());
        text += buf;
    }
    const SpidarFrame f = find_spidar_frame(write_temp("mine", text));
    EXPECT_EQ(f.name, "mine");
    EXPECT_DOUBLE_EQ(f.tension_min_N, 0.5);
    EXPECT_DOUBLE_EQ(f.motors[7].volts_per_newton, -0.2);
    EXPECT_DOUBLE_EQ(f.max_volts(7), 2.0);  // 10 N x 0.2 V/N
}

TEST(SpidarFrame, BadFilesNameTheFileLineFieldAndValue) {
    const std::string head = "[frame]\ntension_min_N = 0.3\ntension_max_N = 6\n";
    const std::string motor = "[[motor]]\nposition_m = [0.07, 0.07, 0.07]\ngrip_point_m = [0.0, 0.01, 0.0]\n"
                              "metres_per_count = 2e-5\nvolts_per_newton = 0.1\n";
    std::string seven;
    for (int i = 0; i < 7; ++i) seven += motor;

    std::string e = error_of(write_temp("count", head + seven));
    EXPECT_NE(e.find("exactly 8 [[motor]]"), std::string::npos) << e;
    EXPECT_NE(e.find("found 7"), std::string::npos) << e;

    const std::string zero_mpc = head + seven +
                                 "[[motor]]\nposition_m = [0.07, 0.07, 0.07]\ngrip_point_m = [0.0, 0.01, 0.0]\n"
                                 "metres_per_count = 0\nvolts_per_newton = 0.1\n";
    const std::string p = write_temp("zero", zero_mpc);
    e = error_of(p);
    EXPECT_NE(e.find(p + ":"), std::string::npos) << e;
    EXPECT_NE(e.find("motor[7].metres_per_count = 0"), std::string::npos) << e;

    e = error_of(write_temp("typo", head + seven + motor + "volts_per_newtom = 1\n"));
    EXPECT_NE(e.find("volts_per_newtom"), std::string::npos) << e;

    e = error_of(write_temp("order", "[frame]\ntension_min_N = 3\ntension_max_N = 2\n" + seven + motor));
    EXPECT_NE(e.find("tension_max_N = 2"), std::string::npos) << e;

    e = error_of(write_temp("syntax", "[frame\n"));
    EXPECT_NE(e.find("TOML syntax error"), std::string::npos) << e;

    e = error_of("/nonexistent/frame.toml");
    EXPECT_NE(e.find("/nonexistent/frame.toml: SPIDAR frame file not found"), std::string::npos) << e;

    try {
        find_spidar_frame("X6");
        ADD_FAILURE() << "X6 is not shipped";
    } catch (const SceneError& err) {
        EXPECT_NE(std::string(err.what()).find("X3 X4 X5"), std::string::npos) << err.what();
    }
}

// ---- pose ---------------------------------------------------------------------------------

SpidarPose random_pose(std::mt19937& rng, double reach_m, double max_angle_rad) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    SpidarPose p;
    p.position_m = reach_m * Vec3(u(rng), u(rng), u(rng));
    Vec3 axis(u(rng), u(rng), u(rng));
    axis.normalize();
    p.orientation = quat_exp(max_angle_rad * std::abs(u(rng)) * axis);
    return p;
}

TEST(SpidarPose, CalibrationAtTheCentreGivesTheCentreLengths) {
    const SpidarFrame f = find_spidar_frame("X5");
    SpidarCounts c{};
    for (int i = 0; i < kSpidarMotors; ++i) c[static_cast<std::size_t>(i)] = 1000 * (i - 3);
    const SpidarCalibration cal = calibrate(f, c);
    SpidarLengths l{};
    lengths_from_counts(f, cal, c, l);
    for (int i = 0; i < kSpidarMotors; ++i) {
        const SpidarMotor& m = f.motors[static_cast<std::size_t>(i)];
        EXPECT_NEAR(l[static_cast<std::size_t>(i)], (m.position_m - m.grip_point_m).norm(), 1e-15);
    }
    // one count more on motor 0 (X5R: -22.5 um per count) shortens its string by 22.5 um
    c[0] += 1;
    SpidarLengths l1{};
    lengths_from_counts(f, cal, c, l1);
    EXPECT_NEAR(l1[0] - l[0], -2.25e-5, 1e-15);
}

TEST(SpidarPose, ExactLengthsGiveThePoseBack) {
    const SpidarFrame f = find_spidar_frame("X5");
    std::mt19937 rng(7);
    PoseSolverSettings s;
    s.max_iterations = 50;
    for (int k = 0; k < 200; ++k) {
        const SpidarPose truth = random_pose(rng, 0.03, 0.5);
        SpidarPose p;  // from the centre
        const PoseSolveResult r = solve_pose(f, string_lengths(f, truth), p, s);
        ASSERT_TRUE(r.converged) << k;
        EXPECT_LT((p.position_m - truth.position_m).norm(), 1e-9) << k;
        EXPECT_LT(p.orientation.angularDistance(truth.orientation), 1e-7) << k;
        EXPECT_LT(r.residual_rms_m, 1e-10);
    }
}

// The resolution's effect at `pose`: each length off by at most half a count, through the
// least-squares pseudo-inverse J+ = (J^T J)^-1 J^T (linearised): the worst-case position (m)
// and angle (rad) error.
std::pair<double, double> resolution_bound(const SpidarFrame& f, const SpidarPose& pose, double half_count_m) {
    StructureMatrix w;
    structure_matrix(f, pose, w);
    const Eigen::Matrix<double, 8, 6> j = w.transpose();
    const Eigen::Matrix<double, 6, 8> pinv = (j.transpose() * j).inverse() * j.transpose();
    const Eigen::Matrix<double, 6, 1> worst = pinv.cwiseAbs().rowwise().sum() * half_count_m;
    return {worst.head<3>().norm(), worst.tail<3>().norm()};
}

// pose -> lengths -> quantised counts -> pose, 1000 random poses in the workspace
TEST(SpidarPose, RoundTripThroughQuantisedCountsIsWithinTheEncoderResolution) {
    for (const char* name : {"X5", "X3"}) {
        const SpidarFrame f = find_spidar_frame(name);
        SpidarSimParams sp;
        SimulatedSpidarHardware hw(f, sp, [](double) { return Vec3::Zero(); });
        const SpidarCalibration cal = calibrate(f, hw.counts_at(SpidarPose{}));
        const double half_count = 0.5 * std::abs(f.motors[0].metres_per_count);
        std::mt19937 rng(11);
        PoseSolverSettings s;
        s.max_iterations = 50;
        double worst_m = 0.0, worst_rad = 0.0;
        for (int k = 0; k < 1000; ++k) {
            const SpidarPose truth = random_pose(rng, 0.025, 0.35);
            SpidarLengths l{};
            lengths_from_counts(f, cal, hw.counts_at(truth), l);
            SpidarPose p;
            const PoseSolveResult r = solve_pose(f, l, p, s);
            ASSERT_TRUE(r.converged) << name << " pose " << k;
            const double em = (p.position_m - truth.position_m).norm();
            const double er = p.orientation.angularDistance(truth.orientation);
            const auto [bound_m, bound_rad] = resolution_bound(f, truth, half_count);
            EXPECT_LE(em, 1.05 * bound_m) << name << " pose " << k;
            EXPECT_LE(er, 1.05 * bound_rad) << name << " pose " << k;
            worst_m = std::max(worst_m, em);
            worst_rad = std::max(worst_rad, er);
        }
        // about 0.1 mm and 0.1 degree (X5: 22.5 um counts on a 15 mm grip)
        EXPECT_LT(worst_m, 1e-4) << name;
        EXPECT_LT(worst_rad, 0.12 * M_PI / 180.0) << name;
        EXPECT_GT(worst_m, 1e-7) << name << ": quantisation must show (the counts were really rounded)";
        std::printf("%s round trip over 1000 poses: worst %.1f um, %.3f deg\n", name, 1e6 * worst_m,
                    worst_rad * 180.0 / M_PI);
    }
}

TEST(SpidarPose, ConvergesFromABadStartOf2cmAnd20Degrees) {
    const SpidarFrame f = find_spidar_frame("X5");
    std::mt19937 rng(3);
    for (int k = 0; k < 100; ++k) {
        const SpidarPose truth = random_pose(rng, 0.02, 0.3);
        std::uniform_real_distribution<double> u(-1.0, 1.0);
        Vec3 dir(u(rng), u(rng), u(rng)), axis(u(rng), u(rng), u(rng));
        SpidarPose p;
        p.position_m = truth.position_m + 0.02 * dir.normalized();
        p.orientation = quat_exp(20.0 * M_PI / 180.0 * axis.normalized()) * truth.orientation;
        // the per-tick budget (8 iterations), over a few ticks at most
        PoseSolveResult r;
        int ticks = 0;
        do {
            r = solve_pose(f, string_lengths(f, truth), p);
            ++ticks;
        } while (!r.converged && ticks < 5);
        EXPECT_TRUE(r.converged) << k;
        EXPECT_LE(ticks, 2) << k;
        EXPECT_LT((p.position_m - truth.position_m).norm(), 1e-8) << k;
        EXPECT_LT(p.orientation.angularDistance(truth.orientation), 1e-6) << k;
    }
}

TEST(SpidarPose, ReportsNonConvergenceAndNeverReturnsANaN) {
    const SpidarFrame f = find_spidar_frame("X5");
    // one iteration from a far start does not converge, and says so
    SpidarPose p;
    SpidarPose truth;
    truth.position_m = Vec3(0.03, -0.02, 0.01);
    PoseSolverSettings one;
    one.max_iterations = 1;
    PoseSolveResult r = solve_pose(f, string_lengths(f, truth), p, one);
    EXPECT_FALSE(r.converged);
    EXPECT_EQ(r.iterations, 1);
    EXPECT_TRUE(p.position_m.allFinite());
    // NaN lengths: the pose is kept, finite = false
    SpidarLengths bad = string_lengths(f, truth);
    bad[2] = std::nan("");
    SpidarPose q;
    q.position_m = Vec3(0.001, 0.002, 0.003);
    r = solve_pose(f, bad, q);
    EXPECT_FALSE(r.finite);
    EXPECT_FALSE(r.converged);
    EXPECT_EQ(q.position_m, Vec3(0.001, 0.002, 0.003));
    EXPECT_TRUE(q.orientation.coeffs().allFinite());
}

// ---- tensions -----------------------------------------------------------------------------

struct TensionCase {
    SpidarFrame frame = find_spidar_frame("X5");
    StructureMatrix w;
    double radius = grip_radius_m(frame);
    explicit TensionCase(const SpidarPose& pose = {}) { structure_matrix(frame, pose, w); }
    TensionResult solve(const Vec3& f, const Vec3& tau, const TensionSettings& s = {},
                        const Tensions& prev = Tensions::Zero()) const {
        return solve_tensions(w, f, tau, frame.tension_min_N, frame.tension_max_N, prev, s, radius);
    }
    double kkt(const Vec3& f, const Vec3& tau, const TensionResult& r, const TensionSettings& s = {},
               const Tensions& prev = Tensions::Zero()) const {
        Mat8 h;
        Tensions b;
        tension_quadratic(w, f, tau, prev, s, radius, h, b);
        return kkt_violation(h, b, r.tension_N, frame.tension_min_N, frame.tension_max_N);
    }
};

TEST(SpidarTension, FeasibleWrenchesAreRealisedTo1e6WithinTheBounds) {
    // w = W t0 with t0 strictly inside the bounds is feasible by construction: the solver must
    // realise it to 1e-6 N and 1e-6 N m, every time
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int k = 0; k < 300; ++k) {
        const TensionCase c(random_pose(rng, 0.02, 0.3));
        const double lo = c.frame.tension_min_N, hi = c.frame.tension_max_N, margin = 0.05 * (hi - lo);
        Tensions t0;
        for (int i = 0; i < kSpidarMotors; ++i) t0[i] = lo + margin + (hi - lo - 2.0 * margin) * u(rng);
        const Vec3 f = c.w.topRows<3>() * t0, tau = c.w.bottomRows<3>() * t0;
        const TensionResult r = c.solve(f, tau);
        EXPECT_TRUE(r.converged) << k;
        EXPECT_TRUE(r.feasible) << k;
        EXPECT_GE(r.tension_N.minCoeff(), lo);
        EXPECT_LE(r.tension_N.maxCoeff(), hi);
        // realised wrench recomputed here from W and t, not taken from the solver
        const Vec3 rf = c.w.topRows<3>() * r.tension_N, rt = c.w.bottomRows<3>() * r.tension_N;
        EXPECT_LT((rf - f).norm(), 1e-6) << k << ": |f| = " << f.norm() << " N";
        EXPECT_LT((rt - tau).norm(), 1e-6) << k << ": |tau| = " << tau.norm() << " N m";
    }
}

TEST(SpidarTension, SolutionsSatisfyTheKktConditions) {
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    int at_upper = 0, at_lower = 0;
    for (int k = 0; k < 300; ++k) {
        const TensionCase c(random_pose(rng, 0.02, 0.3));
        const Vec3 f = 12.0 * Vec3(u(rng), u(rng), u(rng));  // often beyond the 6 N strings
        const Vec3 tau = 0.05 * Vec3(u(rng), u(rng), u(rng));
        TensionSettings s;
        s.continuity = k % 2 ? 0.01 : 0.0;
        const Tensions prev = Tensions::Constant(1.0 + u(rng));
        const TensionResult r = c.solve(f, tau, s, prev);
        ASSERT_TRUE(r.converged) << k;
        EXPECT_LT(c.kkt(f, tau, r, s, prev), 1e-8) << k;
        for (int i = 0; i < kSpidarMotors; ++i) {
            at_upper += r.tension_N[i] >= c.frame.tension_max_N ? 1 : 0;
            at_lower += r.tension_N[i] <= c.frame.tension_min_N ? 1 : 0;
        }
    }
    EXPECT_GT(at_upper, 50) << "the upper bound must have been active";
    EXPECT_GT(at_lower, 50) << "the lower bound must have been active";
}

TEST(SpidarTension, KktCheckRejectsAWrongAnswer) {
    const TensionCase c;
    const Vec3 f(0.5, -1.0, 0.3);
    TensionResult r = c.solve(f, Vec3::Zero());
    ASSERT_LT(c.kkt(f, Vec3::Zero(), r), 1e-8);
    r.tension_N[3] += 0.1;  // perturbed: no longer optimal
    EXPECT_GT(c.kkt(f, Vec3::Zero(), r), 1e-3);
}

TEST(SpidarTension, MatchesAnIndependentProjectedGradientReference) {
    std::mt19937 rng(13);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int k = 0; k < 20; ++k) {
        const TensionCase c(random_pose(rng, 0.02, 0.3));
        const Vec3 f = 10.0 * Vec3(u(rng), u(rng), u(rng));
        TensionSettings s;
        s.regularisation = 1e-3;  // well conditioned, so plain projected gradient converges
        const TensionResult r = c.solve(f, Vec3::Zero(), s);
        Mat8 h;
        Tensions b;
        tension_quadratic(c.w, f, Vec3::Zero(), Tensions::Zero(), s, c.radius, h, b);
        const double step = 1.0 / h.eigenvalues().real().maxCoeff();
        Tensions t = Tensions::Constant(1.0);
        for (int it = 0; it < 200000; ++it)
            t = (t - step * (h * t - b)).cwiseMax(c.frame.tension_min_N).cwiseMin(c.frame.tension_max_N);
        EXPECT_LT((t - r.tension_N).cwiseAbs().maxCoeff(), 1e-6) << k;
    }
}

TEST(SpidarTension, InfeasibleWrenchIsReportedWithItsBestError) {
    const TensionCase c;
    // 100 N down: the X5's eight 6 N strings cannot
    const Vec3 f(0.0, -100.0, 0.0);
    const TensionResult r = c.solve(f, Vec3::Zero());
    EXPECT_FALSE(r.feasible);
    EXPECT_TRUE(r.converged);
    EXPECT_LE(r.tension_N.maxCoeff(), c.frame.tension_max_N);
    EXPECT_LT(c.kkt(f, Vec3::Zero(), r), 1e-8);
    // the best achievable: no tension vector in the box does better on the weighted error
    const double lr = 1.0 / (c.radius * c.radius);
    auto cost = [&](const Tensions& t) {
        return (c.w.topRows<3>() * t - f).squaredNorm() + lr * (c.w.bottomRows<3>() * t).squaredNorm();
    };
    const double best = cost(r.tension_N);
    EXPECT_NEAR(r.force_error_N, (c.w.topRows<3>() * r.tension_N - f).norm(), 1e-12);
    EXPECT_GT(r.force_error_N, 50.0);
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(c.frame.tension_min_N, c.frame.tension_max_N);
    for (int k = 0; k < 20000; ++k) {
        Tensions t;
        for (int i = 0; i < kSpidarMotors; ++i) t[i] = u(rng);
        EXPECT_GE(cost(t), best - 1e-9);
    }
    // the force it does realise points the requested way
    EXPECT_LT(r.force_N.y(), -10.0);
}

TEST(SpidarTension, ContinuityPullsTowardsThePreviousTensions) {
    const TensionCase c;
    const Vec3 f(1.0, 0.5, -0.5);
    const TensionResult plain = c.solve(f, Vec3::Zero());
    const Tensions prev = plain.tension_N + Tensions::Constant(0.7);
    TensionSettings s;
    s.continuity = 1.0;
    const TensionResult smooth = c.solve(f, Vec3::Zero(), s, prev);
    EXPECT_LT((smooth.tension_N - prev).norm(), (plain.tension_N - prev).norm());
    EXPECT_GT(smooth.force_error_N, plain.force_error_N);  // it trades wrench accuracy for it
}

TEST(SpidarTension, SettingsAreValidated) {
    TensionSettings s;
    EXPECT_EQ(validate(s), "");
    s.regularisation = 0.0;
    EXPECT_NE(validate(s).find("strictly convex"), std::string::npos);
    s = {};
    s.lambda_force = -1.0;
    EXPECT_NE(validate(s).find("lambda_force = -1"), std::string::npos);
    PoseSolverSettings p;
    p.max_iterations = 0;
    EXPECT_NE(validate(p).find("max_iterations = 0"), std::string::npos);
}

}  // namespace
}  // namespace oph::haptics

namespace oph::haptics {
namespace {

// The simulated hand's rotational spring turns the grip towards the target orientation (the
// app's shift drag), about the target's axis only, and a bad target holds the last good one.
TEST(SpidarSim, TheHandTurnsTheGripToItsOrientationTargetAboutThatAxis) {
    const SpidarFrame f = find_spidar_frame("X5");
    const Quat turned(Eigen::AngleAxisd(0.3, Vec3::UnitY()));
    bool bad = false;
    SimulatedSpidarHardware hw(f, SpidarSimParams{}, [](double) { return Vec3::Zero(); });
    hw.set_orientation_target([&](double) {
        return bad ? Quat(std::nan(""), 0.0, 0.0, 0.0) : turned;
    });
    const std::array<double, kSpidarMotors> volts{};  // no tension: the hand alone
    std::array<std::int32_t, kSpidarMotors> counts{};
    double worst_off_axis = 0.0;
    for (int k = 0; k < 300; ++k) {  // 0.3 s: omega_r = sqrt(k_r / I) = 177 rad/s, zeta 0.9
        ASSERT_TRUE(hw.exchange(volts, counts));
        const Vec3 theta = quat_log_short(hw.state().pose.orientation);
        worst_off_axis = std::max(worst_off_axis, Vec3(theta.x(), 0.0, theta.z()).norm());
    }
    EXPECT_LT(hw.state().pose.orientation.angularDistance(turned), 1e-4);
    EXPECT_LT(worst_off_axis, 1e-12) << "turned about the target's axis only";
    bad = true;
    for (int k = 0; k < 100; ++k) ASSERT_TRUE(hw.exchange(volts, counts));
    EXPECT_LT(hw.state().pose.orientation.angularDistance(turned), 1e-4) << "a NaN target holds the last good one";
    EXPECT_TRUE(hw.state().pose.orientation.coeffs().allFinite());
}

}  // namespace
}  // namespace oph::haptics
