// The example humanoid: primitives laid out around joint centres at adult proportions
// (fractions of the height), the left side mirrored to the right, then scaled to the height.
#include "autorig/tools/example_character.h"

#include "autorig/core/errors.h"
#include "autorig/embed/templates.h"

#include <cmath>
#include <cstdio>
#include <map>

namespace autorig {

namespace {

struct Builder {
    std::vector<Vec3> V;
    std::vector<Eigen::Vector3i> F;
    int pieces = 0;

    /// One closed piece: a pole, rings of equal size from that pole towards the other,
    /// the other pole. Wound outward whatever the rings' handedness (by the sign of the volume).
    void add_piece(const Vec3& south, const std::vector<std::vector<Vec3>>& rings, const Vec3& north) {
        const int base = int(V.size()), n = int(rings.front().size()), R = int(rings.size());
        const std::size_t first_face = F.size();
        V.push_back(south);
        for (const auto& ring : rings) V.insert(V.end(), ring.begin(), ring.end());
        V.push_back(north);
        auto at = [&](int r, int k) { return base + 1 + r * n + (k % n); };
        const int s = base, t = base + 1 + R * n;
        for (int k = 0; k < n; ++k) F.emplace_back(s, at(0, k + 1), at(0, k));
        for (int r = 0; r + 1 < R; ++r)
            for (int k = 0; k < n; ++k) {
                F.emplace_back(at(r, k), at(r, k + 1), at(r + 1, k + 1));
                F.emplace_back(at(r, k), at(r + 1, k + 1), at(r + 1, k));
            }
        for (int k = 0; k < n; ++k) F.emplace_back(t, at(R - 1, k), at(R - 1, k + 1));
        double volume = 0;
        for (std::size_t f = first_face; f < F.size(); ++f)
            volume += V[std::size_t(F[f][0])].dot(V[std::size_t(F[f][1])].cross(V[std::size_t(F[f][2])]));
        if (volume < 0)
            for (std::size_t f = first_face; f < F.size(); ++f) std::swap(F[f][1], F[f][2]);
        ++pieces;
        last_ = {base, int(V.size()), first_face, F.size()};
    }

    /// The last piece again, mirrored through x = 0 (winding reversed to stay outward).
    void mirror_last() {
        const Last l = last_;
        const int offset = int(V.size()) - l.v0;
        for (int v = l.v0; v < l.v1; ++v)
            V.push_back(Vec3(-V[std::size_t(v)].x(), V[std::size_t(v)].y(), V[std::size_t(v)].z()));
        for (std::size_t f = l.f0; f < l.f1; ++f) F.emplace_back(F[f][0] + offset, F[f][2] + offset, F[f][1] + offset);
        ++pieces;
    }

private:
    struct Last {
        int v0 = 0, v1 = 0;
        std::size_t f0 = 0, f1 = 0;
    } last_;
};

double signed_power(double c, double e) { return std::copysign(std::pow(std::abs(c), e), c); }

/// Superellipsoid around `centre` with local axes the columns of `axes` (poles along the
/// second); exponent 1 is an ellipsoid, smaller is boxier.
void superellipsoid(Builder& b, const Vec3& centre, const Eigen::Matrix3d& axes, const Vec3& radii, double e, int n) {
    const int R = n / 2 - 1;
    std::vector<std::vector<Vec3>> rings(static_cast<std::size_t>(R), std::vector<Vec3>(static_cast<std::size_t>(n)));
    for (int i = 0; i < R; ++i) {
        const double v = -M_PI / 2 + M_PI * (i + 1) / (R + 1);
        for (int k = 0; k < n; ++k) {
            const double u = 2 * M_PI * k / n;
            const Vec3 local(radii.x() * signed_power(std::cos(v), e) * signed_power(std::cos(u), e),
                             radii.y() * signed_power(std::sin(v), e),
                             radii.z() * signed_power(std::cos(v), e) * signed_power(std::sin(u), e));
            rings[std::size_t(i)][std::size_t(k)] = centre + axes * local;
        }
    }
    b.add_piece(centre - radii.y() * axes.col(1), rings, centre + radii.y() * axes.col(1));
}

void ellipsoid(Builder& b, const Vec3& centre, const Vec3& radii, int n) {
    superellipsoid(b, centre, Eigen::Matrix3d::Identity(), radii, 1.0, n);
}

/// Capsule from a (radius ra) to b (radius rb): two half-spheres joined by a cone.
void capsule(Builder& b, const Vec3& a, double ra, const Vec3& c, double rc, int n) {
    const Vec3 w = (c - a).normalized();
    const Vec3 p1 = (std::abs(w.z()) < 0.9 ? w.cross(Vec3::UnitZ()) : w.cross(Vec3::UnitX())).normalized();
    const Vec3 p2 = w.cross(p1);
    const int h = std::max(2, n / 4); // rings per half-sphere, its equator included
    std::vector<std::vector<Vec3>> rings;
    auto ring = [&](const Vec3& centre, double r, double phi) {
        std::vector<Vec3> pts(static_cast<std::size_t>(n));
        for (int k = 0; k < n; ++k) {
            const double u = 2 * M_PI * k / n;
            pts[std::size_t(k)] =
                centre + r * (std::cos(phi) * (std::cos(u) * p1 + std::sin(u) * p2) + std::sin(phi) * w);
        }
        rings.push_back(pts);
    };
    for (int j = 1; j <= h; ++j) ring(a, ra, -M_PI / 2 + M_PI / 2 * j / h);
    for (int j = 0; j < h; ++j) ring(c, rc, M_PI / 2 * j / h);
    b.add_piece(a - ra * w, rings, c + rc * w);
}

void check_range(const char* name, double value, double lo, double hi) {
    if (!(value >= lo && value <= hi))
        throw InputError(std::string("example character: ") + name + " " + std::to_string(value) + " is outside " +
                         std::to_string(lo) + ".." + std::to_string(hi));
}

} // namespace

ExampleCharacter example_character(const ExampleCharacterOptions& o) {
    check_range("height", o.height, 1e-3, 1e4);
    check_range("arm_angle", o.arm_angle, 0, 60);
    check_range("leg_spread", o.leg_spread, 0, 30);
    check_range("shoulder_width", o.shoulder_width, 0.1, 0.4);
    check_range("head_scale", o.head_scale, 0.5, 2.5);
    check_range("limb_thickness", o.limb_thickness, 0.5, 2);
    if (o.segments < 8 || o.segments > 256 || o.segments % 2 != 0)
        throw InputError("example character: segments must be even, 8..256");

    // Laid out at unit height below the head; the head sits on the neck, then the whole
    // figure is shifted onto the floor and scaled to o.height.
    const int n = o.segments;
    const double t = o.limb_thickness, hs = o.head_scale;
    const double arm = o.arm_angle * M_PI / 180, leg = o.leg_spread * M_PI / 180;
    std::map<std::string, Vec3> at; // left joints only; the right ones are mirrored
    Builder b;

    // Trunk: pelvis, belly and chest, each centred on its joint.
    at["hips"] = {0, 0.52, 0};
    at["spine"] = {0, 0.615, 0};
    at["chest"] = {0, 0.725, 0};
    ellipsoid(b, at["hips"], {0.10, 0.065, 0.07}, n);
    ellipsoid(b, at["spine"], {0.085, 0.075, 0.06}, n);
    ellipsoid(b, at["chest"], {0.105, 0.09, 0.07}, n);

    // Neck and head: the skull-base joint where the neck meets the head.
    at["head"] = {0, 0.875, 0};
    capsule(b, {0, 0.79, 0}, 0.03, at["head"], 0.028, n);
    const double head_bottom = 0.868, head_r = 0.066 * hs;
    ellipsoid(b, {0, head_bottom + head_r, 0.005 * hs}, {0.06 * hs, head_r, 0.07 * hs}, n);
    at["headTop"] = {0, head_bottom + 2 * head_r, 0};

    // Arms in the plane z = 0, `arm` below horizontal; the shoulders joined by a yoke.
    const Vec3 d(std::cos(arm), -std::sin(arm), 0), up(std::sin(arm), std::cos(arm), 0);
    at["leftUpperArm"] = {o.shoulder_width / 2, 0.80, 0};
    at["leftLowerArm"] = at["leftUpperArm"] + 0.165 * d;
    at["leftHand"] = at["leftLowerArm"] + 0.145 * d;
    at["leftHandTip"] = at["leftHand"] + 0.105 * d;
    capsule(b, {0, 0.795, 0}, 0.04 * t, at["leftUpperArm"], 0.036 * t, n);
    b.mirror_last();
    capsule(b, at["leftUpperArm"], 0.034 * t, at["leftLowerArm"], 0.027 * t, n);
    b.mirror_last();
    capsule(b, at["leftLowerArm"], 0.027 * t, at["leftHand"], 0.02 * t, n);
    b.mirror_last();
    Eigen::Matrix3d hand_axes;
    hand_axes << up, d, up.cross(d);
    superellipsoid(b, at["leftHand"] + 0.055 * d, hand_axes, Vec3(0.014 * t, 0.055, 0.032 * t), 0.5, n);
    b.mirror_last();

    // Legs leaning `leg` out from the hip joints; the feet point forward, flat on the floor.
    const Vec3 down(std::sin(leg), -std::cos(leg), 0);
    at["leftUpperLeg"] = {0.06, 0.49, 0};
    at["leftLowerLeg"] = at["leftUpperLeg"] + 0.22 * down;
    at["leftFoot"] = at["leftLowerLeg"] + 0.225 * down;
    const Vec3 ankle = at["leftFoot"];
    const double sole = ankle.y() - 0.045;
    at["leftToes"] = {ankle.x(), sole + 0.02, ankle.z() + 0.075}; // the ball of the foot
    at["leftToesTip"] = {ankle.x(), sole + 0.02, ankle.z() + 0.115};
    capsule(b, at["leftUpperLeg"], 0.055 * t, at["leftLowerLeg"], 0.04 * t, n);
    b.mirror_last();
    capsule(b, at["leftLowerLeg"], 0.04 * t, at["leftFoot"], 0.027 * t, n);
    b.mirror_last();
    superellipsoid(b, {ankle.x(), sole + 0.03, ankle.z() + 0.04}, Eigen::Matrix3d::Identity(), {0.03 * t, 0.03, 0.075},
                   0.35, n);
    b.mirror_last();

    // Onto the floor, scaled to the height.
    double lo = b.V.front().y(), hi = lo;
    for (const Vec3& p : b.V) {
        lo = std::min(lo, p.y());
        hi = std::max(hi, p.y());
    }
    const double scale = o.height / (hi - lo);
    auto place = [&](const Vec3& p) { return Vec3(p.x() * scale, (p.y() - lo) * scale, p.z() * scale); };

    ExampleCharacter out;
    out.pieces = b.pieces;
    out.mesh.V.resize(Eigen::Index(b.V.size()), 3);
    for (std::size_t v = 0; v < b.V.size(); ++v) out.mesh.V.row(Eigen::Index(v)) = place(b.V[v]).transpose();
    out.mesh.F.resize(Eigen::Index(b.F.size()), 3);
    for (std::size_t f = 0; f < b.F.size(); ++f) out.mesh.F.row(Eigen::Index(f)) = b.F[f].transpose();
    out.mesh.source = "example character";

    out.skeleton = template_skeleton("human");
    out.skeleton.space = SkeletonSpace::Mesh;
    for (Joint& j : out.skeleton.joints) {
        const bool right = j.name.rfind("right", 0) == 0;
        const auto it = at.find(right ? "left" + j.name.substr(5) : j.name);
        if (it == at.end()) throw RigError("example character: no position for joint " + j.name);
        Vec3 p = it->second;
        if (right) p.x() = -p.x();
        j.position = place(p);
    }
    return out;
}

std::string mesh_to_obj(const Mesh& mesh, const std::string& comment) {
    std::string s;
    if (!comment.empty()) s += "# " + comment + "\n";
    char line[128];
    for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) {
        std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", mesh.V(v, 0), mesh.V(v, 1), mesh.V(v, 2));
        s += line;
    }
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
        std::snprintf(line, sizeof line, "f %d %d %d\n", mesh.F(f, 0) + 1, mesh.F(f, 1) + 1, mesh.F(f, 2) + 1);
        s += line;
    }
    return s;
}

} // namespace autorig
