#pragma once
// Ground pieces: a floor or a flat base the character stands on, modelled with it (a
// common extra in downloaded characters). Left in, it outweighs the feet in the
// orientation vote, fills the space under the soles for the embedding, and is skinned to
// the nearest foot, so that a walk tears the floor. Set aside, it is left out of all
// three; the weights bind it rigidly to the root joint, and the glTF writer puts its
// faces in a node of their own outside the skin, so that it stays put (rig.h).
#include "autorig/core/types.h"
#include "autorig/prep/repair.h"
#include <vector>

namespace autorig {

struct GroundOptions {
    /// A floor spans both feet at least: pieces whose bounding-box diagonal is below this
    /// fraction of the whole mesh's are not candidates.
    double min_size = 0.1;
    /// Flat: thickness along the piece's normal at most this fraction of its narrower side
    /// (a plane, a grid, a disc or slab-like pedestal; not a box or a crate).
    double flatness = 0.25;
    /// Stands on it: the rest of the mesh on one side of the plane, its lowest point within
    /// this fraction of its own extent along the normal from it (below it by no more).
    double contact = 0.03;
    /// The rest's contact region: its vertices this close to its lowest point, as a fraction
    /// of its extent along the normal. All of them must lie over the piece (feet, paws, a
    /// tail tip), so one foot's flat sole is not taken for the ground.
    double contact_band = 0.02;
};

struct GroundPiece {
    int component = -1;   ///< in RepairedMesh::component
    Vec3 normal{0, 1, 0}; ///< unit, from the piece towards the rest of the mesh
    std::size_t faces = 0;
};

/// Candidate ground pieces: pieces that are flat, have the rest of the mesh on one side,
/// touching or nearly, and lie under every part of it that comes that close. Orientation-
/// free; the caller confirms a candidate against the up axis (orient_mesh, orient_mesh.h).
/// Needs at least two components; a piece sharing a vertex with the body is not separate.
std::vector<GroundPiece> find_ground(const RepairedMesh& mesh, const GroundOptions& options = {});

/// `mesh` without the faces of `components`: vertices compacted, maps kept. Input vertices
/// used only by those faces get from_input -1 and `grounded` 1; the components left are
/// renumbered in their order. The report still describes the repair of the whole input.
RepairedMesh without_pieces(const RepairedMesh& mesh, const std::vector<int>& components);

} // namespace autorig
