#include "autorig/embed/shape_proportions.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

namespace autorig {

namespace {

// The human template's own levels, as the slices measure them on an adult-proportioned
// figure: the crotch a little below its hips joint, the narrowest neck just under its
// head joint (the skull base).
constexpr double kTemplateCrotch = 0.44;
constexpr double kTemplateNeck = 0.82;

// One horizontal slice of the inside: a grid over the mesh's x-z box, each cell labelled
// with its connected component (4-neighbours), -1 outside or in an ignored small piece.
struct Slice {
    std::vector<int> label;
    std::vector<int> area; // cells per component
};

class Slicer {
public:
    Slicer(const DistanceField& field, const Eigen::AlignedBox3d& bounds, const ShapeProportionsOptions& opt)
        : bounds_(bounds), opt_(opt) {
        const Vec3 ext = bounds.sizes();
        // Cells relative to the height, so that legs get several across however wide the arms
        // reach; capped for very wide boxes.
        cell_ = std::max(ext.y() / std::max(opt.grid, 4), std::max(ext.x(), ext.z()) / 256.0);
        nx_ = std::max(1, static_cast<int>(std::ceil(ext.x() / cell_)));
        nz_ = std::max(1, static_cast<int>(std::ceil(ext.z() / cell_)));
        // The inside at every slice's cells, in one pass over the field's leaves.
        levels_ = std::max(opt.levels, 10);
        in_ = inside_lattice(field,
                             Vec3(bounds.min().x() + 0.5 * cell_, bounds.min().y() + 0.5 * ext.y() / levels_,
                                  bounds.min().z() + 0.5 * cell_),
                             Vec3(cell_, ext.y() / levels_, cell_), Eigen::Vector3i(nx_, levels_, nz_));
    }
    int nx() const { return nx_; }
    double cell() const { return cell_; }
    int nz() const { return nz_; }
    int column(std::size_t q) const { return static_cast<int>(q) / nz_; }
    int row(std::size_t q) const { return static_cast<int>(q) % nz_; }
    int cells() const { return nx_ * nz_; }
    // Column of the box's middle in x (the mirror plane of a symmetric figure).
    double mid_column() const { return 0.5 * bounds_.sizes().x() / cell_; }

    int levels() const { return levels_; }
    /// Slice l of levels(), at height (l + 0.5) / levels() of the box.
    Slice slice(int l) const {
        Slice s;
        s.label.assign(static_cast<std::size_t>(cells()), -1);
        std::vector<char> in(static_cast<std::size_t>(cells()), 0);
        for (int i = 0; i < nx_; ++i)
            for (int k = 0; k < nz_; ++k) in[idx(i, k)] = in_[(static_cast<std::size_t>(i) * levels_ + l) * nz_ + k];
        std::vector<int> stack;
        for (int start = 0; start < cells(); ++start) {
            if (!in[static_cast<std::size_t>(start)] || s.label[static_cast<std::size_t>(start)] >= 0) continue;
            const int c = static_cast<int>(s.area.size());
            s.area.push_back(0);
            stack.assign(1, start);
            s.label[static_cast<std::size_t>(start)] = c;
            while (!stack.empty()) {
                const int q = stack.back();
                stack.pop_back();
                const int i = q / nz_, k = q % nz_;
                ++s.area[static_cast<std::size_t>(c)];
                const int nb[4][2] = {{i - 1, k}, {i + 1, k}, {i, k - 1}, {i, k + 1}};
                for (const auto& n : nb) {
                    if (n[0] < 0 || n[0] >= nx_ || n[1] < 0 || n[1] >= nz_) continue;
                    const std::size_t r = idx(n[0], n[1]);
                    if (!in[r] || s.label[r] >= 0) continue;
                    s.label[r] = c;
                    stack.push_back(static_cast<int>(r));
                }
            }
        }
        // Small pieces are dropped from the labels (their area stays, set to 0).
        const int largest = s.area.empty() ? 0 : *std::max_element(s.area.begin(), s.area.end());
        for (std::size_t c = 0; c < s.area.size(); ++c)
            if (s.area[c] < opt_.min_piece * largest) s.area[c] = 0;
        for (int& l : s.label)
            if (l >= 0 && s.area[static_cast<std::size_t>(l)] == 0) l = -1;
        return s;
    }

private:
    std::size_t idx(int i, int k) const { return static_cast<std::size_t>(i * nz_ + k); }
    Eigen::AlignedBox3d bounds_;
    ShapeProportionsOptions opt_;
    double cell_ = 1.0;
    int nx_ = 1, nz_ = 1, levels_ = 10;
    std::vector<char> in_; // x slowest, then level, then z
};

// Piecewise-linear through the (from, to) anchors, sorted by `from`.
double remap(double y, const std::vector<std::pair<double, double>>& anchors) {
    if (y <= anchors.front().first) return y - anchors.front().first + anchors.front().second;
    for (std::size_t a = 1; a < anchors.size(); ++a)
        if (y <= anchors[a].first) {
            const auto& [x0, y0] = anchors[a - 1];
            const auto& [x1, y1] = anchors[a];
            return y0 + (y - x0) / (x1 - x0) * (y1 - y0);
        }
    return y - anchors.back().first + anchors.back().second;
}

// Four legs: over the levels where knees and hocks are, an empty run of rows (z) between
// inside rows is the gap between the front and the hind legs; their centres are the mean
// z of the inside rows on either side of it.
void legs_along_z(const Slicer& slicer, const std::vector<Slice>& slices, const Eigen::AlignedBox3d& bounds,
                  ShapeProportions& m) {
    const int L = static_cast<int>(slices.size());
    const int nz = slicer.nz();
    double hind = 0, front = 0;
    int levels = 0, tried = 0;
    int run = 0; // levels showing the gap in a row from the lowest one tried
    for (int l = static_cast<int>(0.08 * L); l < static_cast<int>(0.3 * L); ++l, ++tried) {
        const Slice& s = slices[static_cast<std::size_t>(l)];
        std::vector<char> row(static_cast<std::size_t>(nz), 0);
        for (std::size_t q = 0; q < s.label.size(); ++q)
            if (s.label[q] >= 0) row[static_cast<std::size_t>(slicer.row(q))] = 1;
        // The gap nearest the box's middle: a tail or a neck reaching low can leave a
        // wider one beyond the legs.
        const double middle = 0.5 * nz;
        double nearest = nz;
        int g0 = 0, g1 = 0;
        for (int k = 0; k < nz;) {
            if (row[static_cast<std::size_t>(k)]) {
                ++k;
                continue;
            }
            int e = k;
            while (e < nz && !row[static_cast<std::size_t>(e)]) ++e;
            if (k > 0 && e < nz && e - k >= 2 && std::abs(0.5 * (k + e) - middle) < nearest) {
                nearest = std::abs(0.5 * (k + e) - middle);
                g0 = k;
                g1 = e;
            }
            k = e;
        }
        if (g1 == 0) continue;
        // Only the runs of inside rows next to the gap: a tail or a neck hanging low
        // beyond the legs is no leg.
        int h0 = g0, f1 = g1;
        while (h0 > 0 && row[static_cast<std::size_t>(h0 - 1)]) --h0;
        while (f1 < nz && row[static_cast<std::size_t>(f1)]) ++f1;
        double sh = 0, sf = 0;
        int nh = 0, nf = 0;
        for (std::size_t q = 0; q < s.label.size(); ++q) {
            if (s.label[q] < 0) continue;
            const int r = slicer.row(q);
            if (r >= h0 && r < g0) {
                sh += r + 0.5;
                ++nh;
            }
            if (r >= g1 && r < f1) {
                sf += r + 0.5;
                ++nf;
            }
        }
        if (!nh || !nf) continue;
        hind += sh / nh;
        front += sf / nf;
        if (levels == tried) ++run; // every level so far showed it
        ++levels;
    }
    // Most of those levels must show the gap, else it is a belly low down or a prop; or
    // the lowest of them, for a quarter of them in a row: short legs under a low body.
    if (levels == 0 || (2 * levels < tried && 4 * run < tried)) {
        m.note = "no front and hind legs apart";
        return;
    }
    m.legs_found = true;
    m.hind_z = bounds.min().z() + hind / levels * slicer.cell();
    m.front_z = bounds.min().z() + front / levels * slicer.cell();
}

// Four legs: the template spaced along z so that its front legs stand as far from its hind
// legs as the measured ones (the template's leg levels are those legs_along_z reads: hocks
// and wrists down to the ground). A long body (a sauropod, a dachshund) otherwise gets its
// front legs rooted mid-body; a tall one (long legs or neck set the template's scale) its
// legs spread beyond the body's. Longer: only the spine between hips and chest lengthens.
// Shorter: the whole template shrinks, neck, head and tail no farther than the mesh reaches.
Skeleton stretch_along_legs(const Skeleton& templ, const Eigen::AlignedBox3d& bounds,
                            const ShapeProportionsOptions& options, ShapeProportions& m) {
    const int hind[2] = {templ.find("leftHindFoot"), templ.find("leftHindFootTip")};
    const int front[2] = {templ.find("leftFrontFoot"), templ.find("leftFrontFootTip")};
    if (hind[0] < 0 || hind[1] < 0 || front[0] < 0 || front[1] < 0) return templ;
    const auto z = [&](int j) { return templ.joints[static_cast<std::size_t>(j)].position.z(); };
    const double th = 0.5 * (z(hind[0]) + z(hind[1])), tf = 0.5 * (z(front[0]) + z(front[1]));
    const auto leg = [](const Joint& j, const char* which) { return j.name.find(which) != std::string::npos; };
    double lo = std::numeric_limits<double>::infinity(), hi = -lo, ahead = 0.0, behind = 0.0;
    for (const Joint& j : templ.joints) {
        lo = std::min(lo, j.position.y()), hi = std::max(hi, j.position.y());
        if (leg(j, "Front") || leg(j, "Hind")) continue;
        ahead = std::max(ahead, j.position.z() - tf);
        behind = std::max(behind, th - j.position.z());
    }
    // Template units to the unit box, as the embedding scales the template.
    const double scale = options.template_scale * bounds.sizes().y() / std::max(hi - lo, 1e-12);
    const double spacing = (tf - th) * scale;
    if (!(spacing > 0.0) || !(m.front_z > m.hind_z)) return templ;
    double s = std::clamp((m.front_z - m.hind_z) / spacing, options.min_stretch, options.max_stretch);
    if (s > 1.0 && s < options.min_lengthening) s = 1.0;
    const double tf2 = th + (tf - th) * s;
    Skeleton out = templ;
    const int hips = templ.find("hips"), chest = templ.find("chest");
    if (s > 1.0 && hips >= 0 && chest >= 0 && z(chest) > z(hips)) {
        // Longer than the template: the spine between hips and chest takes the length; the
        // legs, with the hips and chest they hang from, keep their shape (a leg's slant
        // goes with its length, which the height measures).
        const double zh = z(hips), zc = z(chest), shift = tf2 - tf;
        for (Joint& j : out.joints) {
            double& jz = j.position.z();
            if (leg(j, "Hind") || jz <= zh) continue;
            if (leg(j, "Front") || jz >= zc)
                jz += shift;
            else
                jz = zh + (jz - zh) * (zc + shift - zh) / (zc - zh);
        }
    } else {
        // Shorter: the template at the height's scale is too large along the body (long
        // legs or neck set the height), so all of it shrinks, the head and tail no farther
        // than the mesh reaches: from where the template's front legs will stand, which is
        // the measured place only when the factor was not bounded.
        const auto capped = [&](double reach, double room) {
            return reach > 0.0 ? std::clamp(room / (reach * scale), options.min_stretch, s) : s;
        };
        const double s_ahead = capped(ahead, bounds.max().z() - (m.hind_z + spacing * s));
        const double s_behind = capped(behind, m.hind_z - bounds.min().z());
        for (Joint& j : out.joints) {
            double& jz = j.position.z();
            if (leg(j, "Hind"))
                jz = th + (jz - th) * s;
            else if (leg(j, "Front"))
                jz = tf2 + (jz - tf) * s;
            else if (jz >= tf)
                jz = tf2 + (jz - tf) * s_ahead;
            else if (jz <= th)
                jz = th + (jz - th) * s_behind;
            else
                jz = th + (jz - th) * s;
        }
    }
    m.stretch = s;
    m.applied = true;
    return out;
}

} // namespace

std::string describe(const ShapeProportions& m) {
    char buf[160];
    std::string out = "shape proportions:";
    if (m.crotch_found) {
        std::snprintf(buf, sizeof buf, " crotch at %.2f of the height", m.crotch);
        out += buf;
    }
    if (m.neck_found) {
        std::snprintf(buf, sizeof buf, " neck at %.2f of the height", m.neck);
        out += buf;
    }
    if (m.legs_found) {
        std::snprintf(buf, sizeof buf, " hind legs at z %.3f, front legs at z %.3f; template spaced x%.2f", m.hind_z,
                      m.front_z, m.stretch);
        out += buf;
    }
    if (!m.applied) out += " template kept";
    if (!m.note.empty()) out += " (" + m.note + ")";
    return out;
}

Skeleton fit_template_to_shape(const Skeleton& templ, const DistanceField& field, const Eigen::AlignedBox3d& bounds,
                               const ShapeProportionsOptions& options, ShapeProportions* measured) {
    ShapeProportions local;
    ShapeProportions& m = measured ? *measured : local;
    m = ShapeProportions{};
    const bool biped = templ.find("hips") == 0 && templ.find("leftUpperLeg") >= 0 && templ.find("rightUpperLeg") >= 0 &&
                       templ.find("head") >= 0 && templ.find("leftUpperArm") >= 0;
    const bool four_legs = templ.find("hips") == 0 && templ.find("chest") >= 0 && templ.find("leftHindLowerLeg") >= 0 &&
                           templ.find("leftFrontLowerLeg") >= 0 && !biped;
    const double height = bounds.sizes().y();
    if ((!biped && !four_legs) || templ.space != SkeletonSpace::Template || !(height > 0.0)) {
        m.note = "not a biped or four-legged template";
        return templ;
    }
    const Slicer slicer(field, bounds, options);
    const int L = slicer.levels();
    std::vector<Slice> slices;
    slices.reserve(static_cast<std::size_t>(L));
    for (int l = 0; l < L; ++l) slices.push_back(slicer.slice(l));
    if (four_legs) {
        legs_along_z(slicer, slices, bounds, m);
        if (!m.legs_found) return templ;
        return stretch_along_legs(templ, bounds, options, m);
    }
    const auto level = [&](double l) { return (l + 0.5) / L; };

    // The mirror plane: the middle of the gap between the legs low down, the empty run of
    // columns between inside columns nearest the box's middle (a box's middle is off when
    // a prop or one-sided part widens it). Without such a gap the box's middle stands.
    double mid = slicer.mid_column();
    {
        const int nx = slicer.nx();
        double best = 0.2 * nx; // a gap farther out is between a leg and a hand
        for (int l = static_cast<int>(0.02 * L); l < static_cast<int>(0.25 * L); ++l) {
            const Slice& s = slices[static_cast<std::size_t>(l)];
            std::vector<char> col(static_cast<std::size_t>(nx), 0);
            for (std::size_t q = 0; q < s.label.size(); ++q)
                if (s.label[q] >= 0) col[static_cast<std::size_t>(slicer.column(q))] = 1;
            for (int i = 0; i < nx;) {
                if (col[static_cast<std::size_t>(i)]) {
                    ++i;
                    continue;
                }
                int j = i;
                while (j < nx && !col[static_cast<std::size_t>(j)]) ++j;
                const bool inner = i > 0 && j < nx; // inside columns on both sides
                const double centre = 0.5 * (i + j);
                if (inner && std::abs(centre - slicer.mid_column()) < best) {
                    best = std::abs(centre - slicer.mid_column());
                    mid = centre;
                }
                i = j;
            }
            if (best < 0.2 * nx) break; // the lowest level with legs apart decides
        }
    }
    // Per level, whether the inside reaches the mirror plane (a band about it) and either
    // side of it, and the area of the pieces that reach it (the body).
    const double band = 0.5; // the column(s) at the plane: the gap between thighs can be narrow
    std::vector<char> at_mid(static_cast<std::size_t>(L), 0), sides(static_cast<std::size_t>(L), 0);
    std::vector<int> body(static_cast<std::size_t>(L), 0);
    for (int l = 0; l < L; ++l) {
        const Slice& s = slices[static_cast<std::size_t>(l)];
        std::vector<char> reaches(s.area.size(), 0);
        bool left = false, right = false;
        for (std::size_t q = 0; q < s.label.size(); ++q) {
            if (s.label[q] < 0) continue;
            const double x = slicer.column(q) + 0.5;
            if (std::abs(x - mid) <= band)
                reaches[static_cast<std::size_t>(s.label[q])] = 1;
            else if (x < mid)
                left = true;
            else
                right = true;
        }
        // The body's size is the box of its pieces, not their cells: shells with patchy
        // insides (hollow plates, a ribcage) still span their box.
        int x0 = slicer.nx(), x1 = -1, z0 = slicer.nz(), z1 = -1;
        for (std::size_t q = 0; q < s.label.size(); ++q) {
            if (s.label[q] < 0 || !reaches[static_cast<std::size_t>(s.label[q])]) continue;
            x0 = std::min(x0, slicer.column(q));
            x1 = std::max(x1, slicer.column(q));
            z0 = std::min(z0, slicer.row(q));
            z1 = std::max(z1, slicer.row(q));
        }
        if (x1 >= 0) body[static_cast<std::size_t>(l)] = (x1 - x0 + 1) * (z1 - z0 + 1);
        at_mid[static_cast<std::size_t>(l)] = body[static_cast<std::size_t>(l)] > 0;
        sides[static_cast<std::size_t>(l)] = left && right;
    }
    // The crotch: above a level low down where the legs stand apart (inside on both sides,
    // nothing on the plane), the first level from which the plane is inside for a run of
    // levels. Gaps in the legs (separate pieces, thin shells) do not matter; a robe or
    // legs that touch leave no level apart, and the template as it is.
    const int run = std::max(2, L / 40);
    int apart = -1, crotch_level = -1;
    for (int l = static_cast<int>(0.02 * L); l < static_cast<int>(0.3 * L) && apart < 0; ++l)
        if (sides[static_cast<std::size_t>(l)] && !at_mid[static_cast<std::size_t>(l)]) apart = l;
    if (apart < 0) {
        m.note = "no two legs apart near the ground";
    } else {
        for (int l = apart + 1; l + run <= static_cast<int>(0.75 * L) && crotch_level < 0; ++l) {
            bool all = true;
            for (int k = 0; k < run; ++k) all = all && at_mid[static_cast<std::size_t>(l + k)];
            if (all) crotch_level = l;
        }
        if (crotch_level < 0) {
            m.note = "the legs do not join";
        } else {
            m.crotch_found = true;
            m.crotch = crotch_level / double(L); // between this level and the one below
        }
    }

    // The neck: the body's narrowest level against the widest above it (the head) and
    // below it down to the crotch (the torso).
    if (m.crotch_found) {
        const int from = crotch_level;
        // A running maximum over a few levels bridges the gaps between separate pieces
        // stacked up (a skeleton's vertebrae, a robot's plates).
        std::vector<int> area(body.begin() + from, body.end());
        {
            const int w = std::max(1, L / 60);
            std::vector<int> raw = area;
            for (int i = 0; i < static_cast<int>(area.size()); ++i)
                for (int k = std::max(0, i - w); k <= std::min(static_cast<int>(raw.size()) - 1, i + w); ++k)
                    area[static_cast<std::size_t>(i)] =
                        std::max(area[static_cast<std::size_t>(i)], raw[static_cast<std::size_t>(k)]);
        }
        const int n = static_cast<int>(area.size());
        std::vector<int> below(static_cast<std::size_t>(n)), above(static_cast<std::size_t>(n));
        for (int i = 0; i < n; ++i) below[i] = std::max(area[i], i > 0 ? below[i - 1] : 0);
        for (int i = n - 1; i >= 0; --i) above[i] = std::max(area[i], i + 1 < n ? above[i + 1] : 0);
        int best = -1;
        double best_ratio = options.max_neck_ratio;
        for (int i = 1; i + 1 < n; ++i) {
            if (area[i] == 0) continue; // a gap between pieces is no neck
            const double r = area[i] / double(std::min(below[i], above[i]));
            if (r < best_ratio) {
                best_ratio = r;
                best = i;
            }
        }
        if (best < 0) {
            if (m.note.empty()) m.note = "no neck narrower than the head and the torso";
        } else {
            // The middle of the run of levels about as narrow (a neck is a short cylinder).
            int lo = best, hi = best;
            while (lo > 0 && area[lo - 1] <= 1.05 * area[best] && area[lo - 1] > 0) --lo;
            while (hi + 1 < n && area[hi + 1] <= 1.05 * area[best] && area[hi + 1] > 0) ++hi;
            m.neck_found = true;
            m.neck = level(from + 0.5 * (lo + hi));
        }
    }

    // Both levels or neither: a crotch alone (a dinosaur's tail hanging between its legs)
    // is too often something else.
    if (!m.crotch_found || !m.neck_found || m.neck < m.crotch + 0.1) {
        if (m.note.empty()) m.note = "the neck is too close above the crotch";
        return templ;
    }
    const std::vector<std::pair<double, double>> anchors{
        {0.0, 0.0}, {kTemplateCrotch, m.crotch}, {kTemplateNeck, m.neck}, {1.0, 1.0}};
    Skeleton out = templ;
    for (Joint& j : out.joints) j.position.y() = remap(j.position.y(), anchors);
    m.applied = true;
    return out;
}

} // namespace autorig
