// Base cages: OBJ input (with OpenSubdiv's `t` tags) and their conversion to a
// Far::TopologyRefiner through Far::TopologyDescriptor.
#pragma once

#include <Eigen/Dense>

#include <opensubdiv/far/topologyRefiner.h>

#include <iosfwd>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace osdg2::far {

// Bad input: the message is one line that names the file and line (or the
// argument) and the problem, e.g. "cube.obj:12: face index 9 out of range (8 vertices)".
class InputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

enum class BoundaryInterpolation { None = 0, EdgeOnly = 1, EdgeAndCorner = 2 };
// Sdc::Options::FVarLinearInterpolation, in its order (and that of the OBJ
// tag `t facevaryinginterpolateboundary 1/0/0 N`): None is smooth everywhere,
// All linear everywhere (Sdc's default).
enum class FaceVaryingInterpolation { None = 0, CornersOnly, CornersPlus1, CornersPlus2, Boundaries, All };

struct Mesh {
    std::string name;  // the file path, or "<embedded default>" etc.
    std::vector<Eigen::Vector3d> positions;
    std::vector<int> faceVertexCounts;   // one per face, >= 3
    std::vector<int> faceVertexIndices;  // 0-based, concatenated per face
    struct Crease {
        int vertex0, vertex1;
        float sharpness;
    };
    struct Corner {
        int vertex;
        float sharpness;
    };
    std::vector<Crease> creases;
    std::vector<Corner> corners;
    std::vector<int> holes;  // face indices
    // One face-varying channel of texture coordinates: face vertex k (of
    // faceVertexIndices) has uvs[faceUvIndices[k]]. Both empty without one.
    std::vector<Eigen::Vector2d> uvs;
    std::vector<int> faceUvIndices;
    FaceVaryingInterpolation faceVaryingInterpolation = FaceVaryingInterpolation::All;
    BoundaryInterpolation boundaryInterpolation = BoundaryInterpolation::EdgeOnly;
    bool chaikinCreases = false;  // `t creasemethod ... chaikin`
    std::vector<std::string> warnings;  // e.g. ignored hierarchical edits, one line each

    int faceCount() const { return static_cast<int>(faceVertexCounts.size()); }
};

// Reads an OBJ file: `v`, `vt`, `f` (any polygon size, v, v/vt, v//vn,
// v/vt/vn and negative indices), OpenSubdiv's `t` tags (crease, corner, hole,
// interpolateboundary, creasemethod, facevaryinginterpolateboundary;
// hierarchical edits are ignored with a warning). The `vt` indices of the
// faces become the texture coordinate channel when every face has them;
// when only some have, the channel is dropped with a warning naming the
// first face without. Throws InputError naming file and line for unreadable
// files, malformed lines, out-of-range indices, non-finite coordinates,
// faces with fewer than 3 vertices or a repeated vertex, files without
// faces, and (readObj, before reading) files of more than half the memory
// available (far::availableMemory).
// Thread safety: both are reentrant (no shared state).
// Tag indices are 0-based (vertices for crease/corner, faces for hole), as in
// OpenSubdiv's shapes; `name` prefixes every message of parseObj.
Mesh readObj(const std::string& path);
Mesh parseObj(std::istream& in, const std::string& name);

// Builds a Catmark TopologyRefiner, with the texture coordinates as
// face-varying channel 0 when the mesh has them. Throws InputError (naming the mesh) for
// topology OpenSubdiv cannot represent or that osdg2 rejects (see the
// implementation's contract comment for non-manifold cases).
// Thread safety: safe from many threads at once. Far reports problems through
// process-wide callbacks: the first call installs osdg2's (which print, as
// Far's defaults do, outside createTopologyRefiner), once.
std::unique_ptr<OpenSubdiv::Far::TopologyRefiner> createTopologyRefiner(const Mesh& mesh);

// The mesh refined uniformly `levels` times (Far, positions through
// Far::PrimvarRefiner) as a new base cage: the last level's faces, without
// creases, corners or holes. `levels` 0 returns the mesh as it is.
Mesh refineUniformly(const Mesh& mesh, int levels);

// The embedded default mesh used when no file is given: a closed, manifold
// all-quad cage (22 vertices, 20 faces) with vertices of valence 3, 4 and 5.
Mesh defaultMesh();

}  // namespace osdg2::far
