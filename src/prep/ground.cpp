#include "autorig/prep/ground.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <limits>

namespace autorig {

std::vector<GroundPiece> find_ground(const RepairedMesh& mesh, const GroundOptions& options) {
    std::vector<GroundPiece> out;
    const int nc = mesh.component.size() > 0 ? mesh.component.maxCoeff() + 1 : 0;
    if (nc < 2) return out;
    const auto nv = static_cast<std::size_t>(mesh.V.rows());
    // Component of each vertex (faces sharing a vertex share a component), and each
    // component's vertices.
    std::vector<int> vcomp(nv, -1);
    std::vector<std::size_t> faces(static_cast<std::size_t>(nc), 0);
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
        ++faces[static_cast<std::size_t>(mesh.component[f])];
        for (int k = 0; k < 3; ++k) vcomp[static_cast<std::size_t>(mesh.F(f, k))] = mesh.component[f];
    }
    std::vector<std::vector<Eigen::Index>> members(static_cast<std::size_t>(nc));
    for (std::size_t v = 0; v < nv; ++v)
        if (vcomp[v] >= 0) members[static_cast<std::size_t>(vcomp[v])].push_back(static_cast<Eigen::Index>(v));
    // Small pieces are passed over before the rest is looked at (hair cards, plates, eyes:
    // O(own vertices) each), so many-piece meshes pay O(#V) only per large flat piece.
    const double diag = (mesh.V.colwise().maxCoeff() - mesh.V.colwise().minCoeff()).norm();
    for (int c = 0; c < nc; ++c) {
        const std::vector<Eigen::Index>& own = members[static_cast<std::size_t>(c)];
        if (own.size() < 3) continue;
        Vec3 blo = mesh.V.row(own[0]).transpose(), bhi = blo;
        for (Eigen::Index v : own) {
            blo = blo.cwiseMin(mesh.V.row(v).transpose());
            bhi = bhi.cwiseMax(mesh.V.row(v).transpose());
        }
        if ((bhi - blo).norm() < options.min_size * diag) continue;
        // The piece's plane: principal axes of its vertices; the normal is the least spread.
        Vec3 mean = Vec3::Zero();
        for (Eigen::Index v : own) mean += mesh.V.row(v).transpose();
        mean /= double(own.size());
        Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
        for (Eigen::Index v : own) {
            const Vec3 d = mesh.V.row(v).transpose() - mean;
            cov += d * d.transpose();
        }
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
        const Vec3 normal = es.eigenvectors().col(0).normalized();
        const Vec3 e1 = es.eigenvectors().col(1), e2 = es.eigenvectors().col(2);
        constexpr double inf = std::numeric_limits<double>::infinity();
        const auto frame = [&](Eigen::Index v) {
            const Vec3 d = mesh.V.row(v).transpose() - mean;
            return Vec3(d.dot(normal), d.dot(e1), d.dot(e2));
        };
        Vec3 lo(inf, inf, inf), hi(-inf, -inf, -inf); // the piece's extent along normal, e1, e2
        for (Eigen::Index v : own) {
            lo = lo.cwiseMin(frame(v));
            hi = hi.cwiseMax(frame(v));
        }
        const double narrow = std::min(hi.y() - lo.y(), hi.z() - lo.z());
        if (!(narrow > 0) || hi.x() - lo.x() > options.flatness * narrow) continue;
        Vec3 rlo(inf, inf, inf), rhi(-inf, -inf, -inf); // the rest's
        for (std::size_t v = 0; v < nv; ++v) {
            if (vcomp[v] < 0 || vcomp[v] == c) continue;
            rlo = rlo.cwiseMin(frame(static_cast<Eigen::Index>(v)));
            rhi = rhi.cwiseMax(frame(static_cast<Eigen::Index>(v)));
        }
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
            const Vec3 p = frame(static_cast<Eigen::Index>(v));
            if (sign * p.x() > lowest + margin) continue;
            over = p.y() >= lo.y() && p.y() <= hi.y() && p.z() >= lo.z() && p.z() <= hi.z();
        }
        if (!over) continue;
        out.push_back({c, sign * normal, faces[static_cast<std::size_t>(c)]});
    }
    return out;
}

RepairedMesh without_pieces(const RepairedMesh& mesh, const std::vector<int>& components) {
    // The kept faces through repair itself (nothing left to weld: exact duplicates only),
    // which compacts the vertices and ranks the components; then its maps are composed
    // with the mesh's.
    std::vector<char> drop(static_cast<std::size_t>(mesh.F.rows()), 0);
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
        drop[static_cast<std::size_t>(f)] =
            std::find(components.begin(), components.end(), mesh.component[f]) != components.end();
    Mesh kept;
    kept.V = mesh.V;
    kept.F.resize(static_cast<Eigen::Index>(std::count(drop.begin(), drop.end(), 0)), 3);
    std::vector<int> kept_face; // face of `mesh` of each kept face
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
        if (!drop[static_cast<std::size_t>(f)]) {
            kept.F.row(static_cast<Eigen::Index>(kept_face.size())) = mesh.F.row(f);
            kept_face.push_back(static_cast<int>(f));
        }
    RepairOptions exact;
    exact.weld_tolerance = 0.0;
    RepairedMesh out = repair(kept, exact);
    out.report = mesh.report;
    for (int& v : out.to_input) v = mesh.to_input[static_cast<std::size_t>(v)];
    for (int& f : out.face_to_input)
        f = mesh.face_to_input[static_cast<std::size_t>(kept_face[static_cast<std::size_t>(f)])];
    const std::vector<int> from_kept = std::move(out.from_input);
    out.from_input.assign(mesh.from_input.size(), -1);
    out.grounded = mesh.grounded;
    out.grounded.resize(mesh.from_input.size(), 0);
    for (std::size_t i = 0; i < mesh.from_input.size(); ++i) {
        const int r = mesh.from_input[i];
        if (r < 0) continue;
        out.from_input[i] = from_kept[static_cast<std::size_t>(r)];
        if (out.from_input[i] < 0) out.grounded[i] = 1;
    }
    return out;
}

} // namespace autorig
