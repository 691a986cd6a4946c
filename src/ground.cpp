#include "autorig/ground.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <limits>

namespace autorig {

std::vector<GroundPiece> find_ground(const RepairedMesh& mesh, const GroundOptions& options) {
    std::vector<GroundPiece> out;
    const int nc = mesh.component.size() > 0 ? mesh.component.maxCoeff() + 1 : 0;
    if (nc < 2) return out;
    const auto nv = static_cast<std::size_t>(mesh.V.rows());
    // Component of each vertex (faces sharing a vertex share a component).
    std::vector<int> vcomp(nv, -1);
    std::vector<std::size_t> faces(static_cast<std::size_t>(nc), 0);
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
        ++faces[static_cast<std::size_t>(mesh.component[f])];
        for (int k = 0; k < 3; ++k) vcomp[static_cast<std::size_t>(mesh.F(f, k))] = mesh.component[f];
    }
    for (int c = 0; c < nc; ++c) {
        // The piece's plane: principal axes of its vertices; the normal is the least spread.
        Vec3 mean = Vec3::Zero();
        std::size_t n = 0;
        for (std::size_t v = 0; v < nv; ++v)
            if (vcomp[v] == c) mean += mesh.V.row(static_cast<Eigen::Index>(v)).transpose(), ++n;
        if (n < 3) continue;
        mean /= double(n);
        Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
        for (std::size_t v = 0; v < nv; ++v)
            if (vcomp[v] == c) {
                const Vec3 d = mesh.V.row(static_cast<Eigen::Index>(v)).transpose() - mean;
                cov += d * d.transpose();
            }
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
        Vec3 normal = es.eigenvectors().col(0).normalized();
        const Vec3 e1 = es.eigenvectors().col(1), e2 = es.eigenvectors().col(2);
        constexpr double inf = std::numeric_limits<double>::infinity();
        Vec3 lo(inf, inf, inf), hi(-inf, -inf, -inf); // piece extent along normal, e1, e2
        Vec3 rlo(inf, inf, inf), rhi(-inf, -inf, -inf); // the rest's
        for (std::size_t v = 0; v < nv; ++v) {
            if (vcomp[v] < 0) continue;
            const Vec3 d = mesh.V.row(static_cast<Eigen::Index>(v)).transpose() - mean;
            const Vec3 p(d.dot(normal), d.dot(e1), d.dot(e2));
            Vec3& l = vcomp[v] == c ? lo : rlo;
            Vec3& h = vcomp[v] == c ? hi : rhi;
            l = l.cwiseMin(p);
            h = h.cwiseMax(p);
        }
        const double narrow = std::min(hi.y() - lo.y(), hi.z() - lo.z());
        if (!(narrow > 0) || hi.x() - lo.x() > options.flatness * narrow) continue;
        // The rest on one side: flip the normal towards it.
        double below = rlo.x() - hi.x(), extent = rhi.x() - rlo.x();
        if (!(extent > 0)) continue;
        double sign = 1;
        if (below < -options.contact * extent) {
            sign = -1;
            below = lo.x() - rhi.x();
        }
        if (below < -options.contact * extent || below > options.contact * extent) continue;
        // Every vertex of the rest near its lowest point lies over the piece.
        const double lowest = sign > 0 ? rlo.x() : -rhi.x();
        const double margin = options.contact_band * extent;
        bool over = true;
        for (std::size_t v = 0; v < nv && over; ++v) {
            if (vcomp[v] < 0 || vcomp[v] == c) continue;
            const Vec3 d = mesh.V.row(static_cast<Eigen::Index>(v)).transpose() - mean;
            if (sign * d.dot(normal) > lowest + margin) continue;
            const double a = d.dot(e1), b = d.dot(e2);
            over = a >= lo.y() && a <= hi.y() && b >= lo.z() && b <= hi.z();
        }
        if (!over) continue;
        out.push_back({c, sign * normal, faces[static_cast<std::size_t>(c)]});
    }
    return out;
}

RepairedMesh without_pieces(const RepairedMesh& mesh, const std::vector<int>& components) {
    RepairedMesh out;
    out.report = mesh.report;
    const int nc = mesh.component.size() > 0 ? mesh.component.maxCoeff() + 1 : 0;
    std::vector<char> drop(static_cast<std::size_t>(std::max(nc, 0)), 0);
    for (int c : components)
        if (c >= 0 && c < nc) drop[static_cast<std::size_t>(c)] = 1;
    std::vector<int> relabel(drop.size(), -1);
    int next = 0;
    for (std::size_t c = 0; c < drop.size(); ++c)
        if (!drop[c]) relabel[c] = next++;
    std::vector<int> new_index(static_cast<std::size_t>(mesh.V.rows()), -1);
    std::vector<Eigen::Index> kept;
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
        if (drop[static_cast<std::size_t>(mesh.component[f])]) continue;
        kept.push_back(f);
        for (int k = 0; k < 3; ++k) new_index[static_cast<std::size_t>(mesh.F(f, k))] = 0;
    }
    int nv = 0;
    for (std::size_t v = 0; v < new_index.size(); ++v)
        if (new_index[v] == 0) {
            new_index[v] = nv++;
            out.to_input.push_back(mesh.to_input[v]);
        }
    out.V.resize(nv, 3);
    for (std::size_t v = 0; v < new_index.size(); ++v)
        if (new_index[v] >= 0) out.V.row(new_index[v]) = mesh.V.row(static_cast<Eigen::Index>(v));
    out.F.resize(static_cast<Eigen::Index>(kept.size()), 3);
    out.component.resize(static_cast<Eigen::Index>(kept.size()));
    for (std::size_t i = 0; i < kept.size(); ++i) {
        const Eigen::Index f = kept[i];
        for (int k = 0; k < 3; ++k)
            out.F(static_cast<Eigen::Index>(i), k) = new_index[static_cast<std::size_t>(mesh.F(f, k))];
        out.component[static_cast<Eigen::Index>(i)] = relabel[static_cast<std::size_t>(mesh.component[f])];
        out.face_to_input.push_back(mesh.face_to_input[static_cast<std::size_t>(f)]);
    }
    out.from_input.resize(mesh.from_input.size());
    out.grounded = mesh.grounded;
    out.grounded.resize(mesh.from_input.size(), 0);
    for (std::size_t i = 0; i < mesh.from_input.size(); ++i) {
        const int r = mesh.from_input[i];
        out.from_input[i] = r >= 0 ? new_index[static_cast<std::size_t>(r)] : -1;
        if (r >= 0 && out.from_input[i] < 0) out.grounded[i] = 1;
    }
    return out;
}

} // namespace autorig
