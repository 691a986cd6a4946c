// CPU preview renderer: orthographic z-buffer rasterizer with deferred Lambert shading,
// weight colouring, a fixed test pose by linear blend skinning, and a skeleton overlay.
#include "autorig/tools/preview.h"

#include "autorig/core/errors.h"
#include "autorig/core/file_util.h"
#include "autorig/core/parallel.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>

namespace autorig {

namespace {

constexpr double kPi = 3.14159265358979323846;
using Color = Eigen::Vector3f;

const Color kGrey(0.75f, 0.75f, 0.75f);
const Color kBackground(0.15f, 0.16f, 0.19f);
const Color kLeft(0.2f, 0.55f, 1.0f);   // character's left: blue
const Color kRight(1.0f, 0.35f, 0.2f);  // character's right: red-orange
const Color kCentre(1.0f, 0.86f, 0.1f); // neither: yellow
const Color kOutline(0.05f, 0.05f, 0.05f);

std::string lower(std::string s) {
    for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

bool starts_with(const std::string& s, const std::string& p) { return s.compare(0, p.size(), p) == 0; }

// Saturated blue -> teal -> yellow -> red ramp; never grey, so weight 0 (grey) stays
// distinguishable from any positive weight.
Color heat(float t) {
    static const std::array<Color, 4> stops{Color(0.1f, 0.2f, 1.0f), Color(0.0f, 0.8f, 0.6f), Color(1.0f, 0.85f, 0.0f),
                                            Color(1.0f, 0.1f, 0.05f)};
    t = std::min(1.0f, std::max(0.0f, t)) * 3.0f;
    const int i = std::min(2, int(t));
    const float f = t - float(i);
    return stops[i] * (1 - f) + stops[i + 1] * f;
}

// A distinct hue per joint (golden-ratio steps around the colour wheel).
Color palette(int j) {
    const double h = std::fmod(0.13 + 0.6180339887498949 * j, 1.0) * 6.0;
    const double s = 0.65, v = 0.95;
    const int k = int(h) % 6;
    const double f = h - std::floor(h);
    const double p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
    double r = 0, g = 0, b = 0;
    switch (k) {
    case 0:
        r = v, g = t, b = p;
        break;
    case 1:
        r = q, g = v, b = p;
        break;
    case 2:
        r = p, g = v, b = t;
        break;
    case 3:
        r = p, g = q, b = v;
        break;
    case 4:
        r = t, g = p, b = v;
        break;
    default:
        r = v, g = p, b = q;
        break;
    }
    return Color(float(r), float(g), float(b));
}

Color side_color(const std::string& name) {
    const std::string n = lower(name);
    if (starts_with(n, "left")) return kLeft;
    if (starts_with(n, "right")) return kRight;
    return kCentre;
}

Eigen::Matrix3d axis_angle(const Vec3& axis, double degrees) {
    return Eigen::AngleAxisd(degrees * kPi / 180.0, axis.normalized()).toRotationMatrix();
}

// Rotation of joint `name` in the test pose, in rest-pose world axes (canonical frame),
// for the character's left side; the right side uses the mirror image through x = 0.
// `bone` is the rest direction from the joint to its first child (for twists).
bool test_rotation(const std::string& name, const Vec3& bone, Eigen::Matrix3d& R) {
    std::string n = name;
    bool right = false, sided = false;
    if (starts_with(n, "left")) {
        n = n.substr(4);
        sided = true;
    } else if (starts_with(n, "right")) {
        n = n.substr(5);
        right = sided = true;
    }
    const Vec3 X(1, 0, 0), Y(0, 1, 0), Z(0, 0, 1);
    Vec3 b = right ? Vec3(-bone.x(), bone.y(), bone.z()) : bone; // mirrored to the left side
    if (b.norm() < 1e-12) b = X;
    if (n == "UpperArm")
        R = axis_angle(Y, -30) * axis_angle(Z, -40); // down, then forward
    else if (n == "LowerArm")
        R = axis_angle(Y, -60) * axis_angle(b, 45); // twist then bend forward
    else if (n == "UpperLeg" || n == "FrontUpperLeg")
        R = axis_angle(X, -30); // thigh forward
    else if (n == "LowerLeg" || n == "FrontLowerLeg")
        R = axis_angle(X, 60); // knee back
    else if (n == "HindUpperLeg")
        R = axis_angle(X, 25);
    else if (n == "HindLowerLeg")
        R = axis_angle(X, -45);
    else if (n == "spine" && !sided)
        R = axis_angle(X, 15) * axis_angle(Y, 15); // twist, lean forward
    else if (n == "chest" && !sided)
        R = axis_angle(X, 10);
    else if (n == "head" && !sided)
        R = axis_angle(Y, 25);
    else
        return false;
    if (right) {
        const Eigen::Matrix3d M = Eigen::Vector3d(-1, 1, 1).asDiagonal();
        R = M * R * M;
    }
    return true;
}

// Joint global transforms (canonical space) of the test pose: G_j = G_parent * (p_j R_j -p_j).
std::vector<Eigen::Affine3d> test_pose_transforms(const Skeleton& sk, const Points& Jc) {
    const int n = int(sk.joints.size());
    std::vector<Eigen::Affine3d> G(std::size_t(n), Eigen::Affine3d::Identity());
    for (int j = 0; j < n; ++j) {
        const Vec3 p = Jc.row(j).transpose();
        Vec3 bone(0, 0, 0);
        const std::vector<int> ch = sk.children(j);
        if (!ch.empty()) bone = Jc.row(ch[0]).transpose() - p;
        Eigen::Matrix3d R;
        Eigen::Affine3d L = Eigen::Affine3d::Identity();
        if (test_rotation(sk.joints[std::size_t(j)].name, bone, R))
            L = Eigen::Translation3d(p) * Eigen::Affine3d(R) * Eigen::Translation3d(-p);
        const int par = sk.joints[std::size_t(j)].parent;
        G[std::size_t(j)] = par >= 0 ? G[std::size_t(par)] * L : L;
    }
    return G;
}

Points joints_canonical(const Rig& rig) {
    Points J(Eigen::Index(rig.skeleton.joints.size()), 3);
    for (std::size_t j = 0; j < rig.skeleton.joints.size(); ++j)
        J.row(Eigen::Index(j)) = rig.frame.to_canonical(rig.skeleton.joints[j].position).transpose();
    return J;
}

// Area-weighted vertex normals of the drawn positions.
Eigen::MatrixXf vertex_normals(const Points& P, const Triangles& F) {
    Eigen::MatrixXf N = Eigen::MatrixXf::Zero(P.rows(), 3);
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
        const Vec3 a = P.row(F(f, 0)).transpose(), b = P.row(F(f, 1)).transpose(), c = P.row(F(f, 2)).transpose();
        const Eigen::Vector3f n = (b - a).cross(c - a).cast<float>();
        for (int k = 0; k < 3; ++k) N.row(F(f, k)) += n.transpose();
    }
    for (Eigen::Index v = 0; v < N.rows(); ++v) {
        const float len = N.row(v).norm();
        if (len > 0) N.row(v) /= len;
    }
    return N;
}

void check_mesh(const Rig& rig) {
    if (rig.mesh.V.rows() == 0 || rig.mesh.F.rows() == 0)
        throw RigError((rig.mesh.source.empty() ? std::string("rig") : rig.mesh.source) +
                       ": nothing to preview, the mesh has no triangles");
    if (rig.mesh.F.rows() > 0 && (rig.mesh.F.minCoeff() < 0 || rig.mesh.F.maxCoeff() >= rig.mesh.V.rows()))
        throw RigError(rig.mesh.source + ": triangle index out of range");
}

void check_weights(const Rig& rig, const char* why) {
    if (rig.weights.rows() != rig.mesh.V.rows() || rig.weights.cols() != Eigen::Index(rig.skeleton.joints.size()))
        throw InputError((rig.mesh.source.empty() ? std::string("rig") : rig.mesh.source) + ": " + why +
                         " needs weights of #V by #joints (" + std::to_string(rig.mesh.V.rows()) + " by " +
                         std::to_string(rig.skeleton.joints.size()) + "), got " + std::to_string(rig.weights.rows()) +
                         " by " + std::to_string(rig.weights.cols()));
}

int find_joint(const Rig& rig, const std::string& name) {
    const int j = rig.skeleton.find(name);
    if (j >= 0) return j;
    std::string names;
    for (std::size_t k = 0; k < rig.skeleton.joints.size() && k < 12; ++k)
        names += (k ? ", " : "") + rig.skeleton.joints[k].name;
    if (rig.skeleton.joints.size() > 12) names += ", ...";
    throw InputError("--weights: no joint named '" + name + "' (joints: " + names + ")");
}

// Pixel writes of the overlay: anti-aliased coverage blended into RGB floats.
struct Canvas {
    int width = 0, height = 0;
    std::vector<float> rgb; // width*height*3
    void blend(int x, int y, const Color& c, float a) {
        if (x < 0 || y < 0 || x >= width || y >= height || a <= 0) return;
        float* p = &rgb[(std::size_t(y) * std::size_t(width) + std::size_t(x)) * 3];
        a = std::min(a, 1.0f);
        for (int k = 0; k < 3; ++k) p[k] = p[k] * (1 - a) + c[k] * a;
    }
    // Segment of the given width (pixels) from a to b, clipped to the tile [x0, x1).
    void line(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double w, const Color& c, int x0, int x1) {
        const double r = w / 2;
        const int xa = std::max(x0, int(std::floor(std::min(a.x(), b.x()) - r - 1)));
        const int xb = std::min(x1 - 1, int(std::ceil(std::max(a.x(), b.x()) + r + 1)));
        const int ya = std::max(0, int(std::floor(std::min(a.y(), b.y()) - r - 1)));
        const int yb = std::min(height - 1, int(std::ceil(std::max(a.y(), b.y()) + r + 1)));
        const Eigen::Vector2d d = b - a;
        const double dd = d.squaredNorm();
        for (int y = ya; y <= yb; ++y)
            for (int x = xa; x <= xb; ++x) {
                const Eigen::Vector2d p(x + 0.5, y + 0.5);
                const double t = dd > 0 ? std::clamp((p - a).dot(d) / dd, 0.0, 1.0) : 0.0;
                const double dist = (p - (a + t * d)).norm();
                blend(x, y, c, float(r + 0.5 - dist));
            }
    }
    void disc(const Eigen::Vector2d& c0, double r, const Color& c, int x0, int x1) { line(c0, c0, 2 * r, c, x0, x1); }
};

Vec3 view_axis(PreviewView v, int which) {
    // which: 0 right, 1 up, 2 toward camera
    switch (v) {
    case PreviewView::Front:
        return which == 0 ? Vec3(1, 0, 0) : which == 1 ? Vec3(0, 1, 0) : Vec3(0, 0, 1);
    case PreviewView::Side:
        return which == 0 ? Vec3(0, 0, -1) : which == 1 ? Vec3(0, 1, 0) : Vec3(1, 0, 0);
    case PreviewView::Top:
        return which == 0 ? Vec3(1, 0, 0) : which == 1 ? Vec3(0, 0, -1) : Vec3(0, 1, 0);
    }
    return Vec3(0, 0, 0);
}

} // namespace

PreviewView parse_preview_view(const std::string& s) {
    const std::string l = lower(s);
    if (l == "front") return PreviewView::Front;
    if (l == "side") return PreviewView::Side;
    if (l == "top") return PreviewView::Top;
    throw InputError("unknown view '" + s + "' (expected front, side or top)");
}

const char* to_string(PreviewView v) {
    switch (v) {
    case PreviewView::Front:
        return "front";
    case PreviewView::Side:
        return "side";
    case PreviewView::Top:
        return "top";
    }
    return "?";
}

std::vector<PreviewView> parse_preview_views(const std::string& s) {
    std::vector<PreviewView> out;
    std::size_t start = 0;
    while (start <= s.size()) {
        const std::size_t comma = s.find(',', start);
        const std::string part = s.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        if (!part.empty()) out.push_back(parse_preview_view(part));
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    if (out.empty()) throw InputError("no views given (expected e.g. front,side,top)");
    return out;
}

Vec3 PreviewViewport::project(const Vec3& p) const {
    const Vec3 d = p - center;
    return Vec3(x0 + size / 2.0 + d.dot(right) * pixels_per_unit, y0 + size / 2.0 - d.dot(up) * pixels_per_unit,
                d.dot(toward_camera));
}

Points preview_positions(const Rig& rig, PreviewPose pose) {
    Points P = rig.frame.to_canonical(rig.mesh.V);
    if (pose == PreviewPose::Rest) return P;
    check_weights(rig, "--pose test");
    const std::vector<Eigen::Affine3d> G = test_pose_transforms(rig.skeleton, joints_canonical(rig));
    Points Q = Points::Zero(P.rows(), 3);
    for (Eigen::Index v = 0; v < P.rows(); ++v) {
        const Vec3 p = P.row(v).transpose();
        if (std::size_t(v) < rig.ground.size() && rig.ground[std::size_t(v)]) { // its own unskinned node
            Q.row(v) = p.transpose();
            continue;
        }
        Vec3 q(0, 0, 0);
        double wsum = 0;
        for (Weights::InnerIterator it(rig.weights, v); it; ++it) {
            q += it.value() * (G[std::size_t(it.col())] * p);
            wsum += it.value();
        }
        // Unweighted vertices stay where they are; partial rows are renormalized.
        Q.row(v) = (wsum > 0 ? Vec3(q / wsum) : p).transpose();
    }
    return Q;
}

Points preview_joint_positions(const Rig& rig, PreviewPose pose) {
    Points J = joints_canonical(rig);
    if (pose == PreviewPose::Rest) return J;
    const std::vector<Eigen::Affine3d> G = test_pose_transforms(rig.skeleton, J);
    for (Eigen::Index j = 0; j < J.rows(); ++j) J.row(j) = (G[std::size_t(j)] * Vec3(J.row(j).transpose())).transpose();
    return J;
}

Eigen::MatrixXf preview_vertex_colors(const Rig& rig, const PreviewOptions& options) {
    const Eigen::Index nv = rig.mesh.V.rows();
    Eigen::MatrixXf C(nv, 3);
    C.rowwise() = kGrey.transpose();
    if (options.weights.empty()) return C;
    check_weights(rig, "--weights");
    if (options.weights == "all") {
        for (Eigen::Index v = 0; v < nv; ++v) {
            int best = -1;
            double bw = 0;
            for (Weights::InnerIterator it(rig.weights, v); it; ++it)
                if (it.value() > bw) bw = it.value(), best = int(it.col());
            if (best >= 0) C.row(v) = palette(best).transpose();
        }
        return C;
    }
    const int j = find_joint(rig, options.weights);
    for (Eigen::Index v = 0; v < nv; ++v) {
        const double w = rig.weights.coeff(v, j);
        if (w > 0) C.row(v) = heat(float(w)).transpose();
    }
    return C;
}

Image render_preview(const Rig& rig, const PreviewOptions& options) {
    check_mesh(rig);
    if (options.views.empty()) throw InputError("preview: no views given");
    if (options.size < 16 || options.size > 8192)
        throw InputError("preview: size " + std::to_string(options.size) + " is outside 16..8192");
    // Each view at most once, and all of them together no more pixels than one 8192 tile: the
    // image and its depth buffer take about 16 bytes a pixel.
    for (std::size_t a = 0; a < options.views.size(); ++a)
        for (std::size_t b = 0; b < a; ++b)
            if (options.views[a] == options.views[b]) throw InputError("preview: a view is given twice in --views");
    const long long pixels =
        static_cast<long long>(options.size) * options.size * static_cast<long long>(options.views.size());
    if (pixels > kMaxPreviewPixels)
        throw InputError("preview: " + std::to_string(options.views.size()) + " views of " +
                         std::to_string(options.size) + " pixels are more than " +
                         std::to_string(kMaxPreviewPixels / 1000000) + " million pixels; choose a smaller --size");
    if (!(options.margin >= 0 && options.margin < 0.45)) throw InputError("preview: margin must be in [0, 0.45)");

    const Points P = preview_positions(rig, options.pose);
    const Points J = options.skeleton ? preview_joint_positions(rig, options.pose) : Points(0, 3);
    const Eigen::MatrixXf N = vertex_normals(P, rig.mesh.F);
    const Triangles& F = rig.mesh.F;

    // Surface colouring: categorical (per vertex, nearest vertex wins) or a scalar
    // weight interpolated across the triangle before the colour ramp.
    enum class Mode { Plain, Dominant, Heat } mode = Mode::Plain;
    Eigen::MatrixXf C;
    Eigen::VectorXf wj;
    if (options.weights == "all") {
        mode = Mode::Dominant;
        C = preview_vertex_colors(rig, options);
    } else if (!options.weights.empty()) {
        mode = Mode::Heat;
        check_weights(rig, "--weights");
        const int j = find_joint(rig, options.weights);
        wj = Eigen::VectorXf::Zero(rig.mesh.V.rows());
        for (Eigen::Index v = 0; v < wj.size(); ++v) wj[v] = float(rig.weights.coeff(v, j));
    }

    const int S = options.size;
    const int nviews = int(options.views.size());
    Image img;
    img.width = S * nviews;
    img.height = S;
    const std::size_t npix = std::size_t(img.width) * std::size_t(img.height);
    img.rgba.assign(npix * 4, 255);
    img.mask.assign(npix, 0);
    img.face.assign(npix, -1);
    img.viewports.resize(std::size_t(nviews));
    Canvas canvas;
    canvas.width = img.width;
    canvas.height = img.height;
    canvas.rgb.resize(npix * 3);

    // Each view writes only its own tile, so the views can run in parallel.
    parallel_for(std::size_t(nviews), options.threads, [&](std::size_t vi) {
        PreviewViewport& vp = img.viewports[vi];
        vp.view = options.views[vi];
        vp.x0 = int(vi) * S;
        vp.y0 = 0;
        vp.size = S;
        vp.right = view_axis(vp.view, 0);
        vp.up = view_axis(vp.view, 1);
        vp.toward_camera = view_axis(vp.view, 2);
        const Eigen::VectorXd sx = P * vp.right, sy = P * vp.up, sz = P * vp.toward_camera;
        const double ex = sx.maxCoeff() - sx.minCoeff(), ey = sy.maxCoeff() - sy.minCoeff();
        vp.center = vp.right * (sx.maxCoeff() + sx.minCoeff()) / 2 + vp.up * (sy.maxCoeff() + sy.minCoeff()) / 2 +
                    vp.toward_camera * (sz.maxCoeff() + sz.minCoeff()) / 2;
        const double ext = std::max(ex, ey);
        vp.pixels_per_unit = ext > 0 ? S * (1 - 2 * options.margin) / ext : 1.0;

        // Screen positions of all vertices (tile-local x).
        const Eigen::Index nv = P.rows();
        const std::size_t nvs = static_cast<std::size_t>(nv);
        std::vector<float> X(nvs), Yv(nvs), Z(nvs);
        for (Eigen::Index v = 0; v < nv; ++v) {
            const Vec3 q = vp.project(P.row(v).transpose());
            X[std::size_t(v)] = float(q.x() - vp.x0);
            Yv[std::size_t(v)] = float(q.y());
            Z[std::size_t(v)] = float(q.z());
        }

        // Visibility pass: nearest triangle per pixel centre and its barycentrics.
        const std::size_t tp = std::size_t(S) * std::size_t(S);
        std::vector<float> depth(tp, -std::numeric_limits<float>::infinity());
        std::vector<int> tri(tp, -1);
        std::vector<float> bary(tp * 2, 0.f);
        for (Eigen::Index f = 0; f < F.rows(); ++f) {
            const int a = F(f, 0), b = F(f, 1), c = F(f, 2);
            const float ax = X[std::size_t(a)], ay = Yv[std::size_t(a)], bx = X[std::size_t(b)],
                        by = Yv[std::size_t(b)], cx = X[std::size_t(c)], cy = Yv[std::size_t(c)];
            const float area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
            if (!(std::fabs(area) > 0)) continue;
            const int xa = std::max(0, int(std::ceil(std::min({ax, bx, cx}) - 0.5f)));
            const int xb = std::min(S - 1, int(std::floor(std::max({ax, bx, cx}) - 0.5f)));
            const int ya = std::max(0, int(std::ceil(std::min({ay, by, cy}) - 0.5f)));
            const int yb = std::min(S - 1, int(std::floor(std::max({ay, by, cy}) - 0.5f)));
            if (xa > xb || ya > yb) continue;
            const float inv = 1.0f / area;
            for (int y = ya; y <= yb; ++y) {
                const float py = float(y) + 0.5f;
                for (int x = xa; x <= xb; ++x) {
                    const float px = float(x) + 0.5f;
                    // Barycentrics of b and c (and a = 1 - both); sign-independent via inv.
                    const float l1 = ((px - ax) * (cy - ay) - (py - ay) * (cx - ax)) * inv;
                    const float l2 = ((bx - ax) * (py - ay) - (by - ay) * (px - ax)) * inv;
                    const float l0 = 1.0f - l1 - l2;
                    if (l0 < 0 || l1 < 0 || l2 < 0) continue;
                    const float z = l0 * Z[std::size_t(a)] + l1 * Z[std::size_t(b)] + l2 * Z[std::size_t(c)];
                    const std::size_t i = std::size_t(y) * std::size_t(S) + std::size_t(x);
                    if (z > depth[i]) {
                        depth[i] = z;
                        tri[i] = int(f);
                        bary[2 * i] = l1;
                        bary[2 * i + 1] = l2;
                    }
                }
            }
        }

        // Shading pass: Lambert with a light from the upper left front of the camera.
        const Eigen::Vector3f light =
            (-0.4 * vp.right + 0.6 * vp.up + 0.7 * vp.toward_camera).normalized().cast<float>();
        const Eigen::Vector3f tc = vp.toward_camera.cast<float>();
        for (int y = 0; y < S; ++y)
            for (int x = 0; x < S; ++x) {
                const std::size_t i = std::size_t(y) * std::size_t(S) + std::size_t(x);
                const std::size_t gi = std::size_t(y) * std::size_t(img.width) + std::size_t(vp.x0 + x);
                float* out = &canvas.rgb[gi * 3];
                const int f = tri[i];
                if (f < 0) {
                    for (int k = 0; k < 3; ++k) out[k] = kBackground[k];
                    continue;
                }
                img.mask[gi] = 1;
                img.face[gi] = f;
                const float l1 = bary[2 * i], l2 = bary[2 * i + 1], l0 = 1 - l1 - l2;
                const int va = F(f, 0), vb = F(f, 1), vc = F(f, 2);
                Eigen::Vector3f n =
                    l0 * N.row(va).transpose() + l1 * N.row(vb).transpose() + l2 * N.row(vc).transpose();
                if (n.squaredNorm() < 1e-12f) {
                    const Vec3 A = P.row(va).transpose();
                    n = (Vec3(P.row(vb).transpose()) - A).cross(Vec3(P.row(vc).transpose()) - A).cast<float>();
                }
                n.normalize();
                if (n.dot(tc) < 0) n = -n; // two-sided: open meshes show their inside lit
                const float shade = 0.3f + 0.7f * std::max(0.0f, n.dot(light));
                Color col = kGrey;
                if (mode == Mode::Dominant) {
                    const int vn = l0 >= l1 && l0 >= l2 ? va : (l1 >= l2 ? vb : vc);
                    col = C.row(vn).transpose();
                } else if (mode == Mode::Heat) {
                    const float w = l0 * wj[va] + l1 * wj[vb] + l2 * wj[vc];
                    if (w > 0) col = heat(w);
                }
                for (int k = 0; k < 3; ++k) out[k] = col[k] * shade;
            }

        // Skeleton overlay, drawn over the surface so that buried joints show.
        if (options.skeleton && J.rows() > 0) {
            vp.joints.resize(std::size_t(J.rows()));
            for (Eigen::Index j = 0; j < J.rows(); ++j)
                vp.joints[std::size_t(j)] = vp.project(J.row(j).transpose()).head<2>();
            const double w = std::max(1.5, S / 220.0), r = std::max(2.0, S / 120.0);
            const int x1 = vp.x0 + S;
            // Side by name; joints without a left/right name but with a mirror partner
            // go by the side of the body they sit on in the rest pose (+X = left).
            std::vector<Color> side(rig.skeleton.joints.size());
            for (std::size_t j = 0; j < side.size(); ++j) {
                const Joint& jt = rig.skeleton.joints[j];
                side[j] = side_color(jt.name);
                if (side[j] == kCentre && jt.symmetric >= 0) {
                    const double x = rig.frame.to_canonical(jt.position).x();
                    const double xm =
                        rig.frame.to_canonical(rig.skeleton.joints[std::size_t(jt.symmetric)].position).x();
                    if (x != xm) side[j] = x > xm ? kLeft : kRight;
                }
            }
            for (std::size_t j = 0; j < rig.skeleton.joints.size(); ++j) {
                const int par = rig.skeleton.joints[j].parent;
                if (par < 0) continue;
                canvas.line(vp.joints[std::size_t(par)], vp.joints[j], w + 2, kOutline, vp.x0, x1);
            }
            for (std::size_t j = 0; j < rig.skeleton.joints.size(); ++j) {
                const int par = rig.skeleton.joints[j].parent;
                if (par < 0) continue;
                canvas.line(vp.joints[std::size_t(par)], vp.joints[j], w, side[j], vp.x0, x1);
            }
            for (std::size_t j = 0; j < rig.skeleton.joints.size(); ++j) {
                canvas.disc(vp.joints[j], r + 1, kOutline, vp.x0, x1);
                canvas.disc(vp.joints[j], r, side[j], vp.x0, x1);
            }
        }
    });

    for (std::size_t i = 0; i < npix; ++i)
        for (int k = 0; k < 3; ++k)
            img.rgba[i * 4 + std::size_t(k)] =
                std::uint8_t(std::lround(std::min(1.0f, std::max(0.0f, canvas.rgb[i * 3 + std::size_t(k)])) * 255.0f));
    return img;
}

void save_png(const std::string& path, const Image& image) {
    std::string bytes;
    try {
        bytes = encode_png(image);
    } catch (const OutputError& e) {
        throw OutputError(path + ": " + e.what());
    }
    write_file_atomically(path, bytes);
}

ImageFormat image_format_of(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (ext == ".png") return ImageFormat::Png;
    if (ext == ".jpg" || ext == ".jpeg") return ImageFormat::Jpeg;
    throw InputError(path + ": cannot write " + (ext.empty() ? std::string("a picture without an extension") : ext) +
                     " (a preview is .png, .jpg or .jpeg)");
}

void save_image(const std::string& path, const Image& image) {
    const ImageFormat format = image_format_of(path);
    std::string bytes;
    try {
        bytes = format == ImageFormat::Jpeg ? encode_jpeg(image) : encode_png(image);
    } catch (const OutputError& e) {
        throw OutputError(path + ": " + e.what());
    }
    write_file_atomically(path, bytes);
}

void write_preview(const Rig& rig, const std::string& path, const PreviewOptions& options) {
    save_image(path, render_preview(rig, options));
}

} // namespace autorig
