// CPU evaluation of an osdg2::far::PatchTable with Osd::CpuEvaluator's
// conventions (Osd::BufferDescriptor, Osd::PatchCoord), in float or double,
// plus curvature helpers.
#pragma once

#include "osdg2/far/patch_table.h"

#include <opensubdiv/osd/bufferDescriptor.h>
#include <opensubdiv/osd/types.h>

#include <Eigen/Dense>

#include <vector>

namespace osdg2::osd {

// OpenSubdiv's buffer layout and patch coordinate, by the names an Osd program
// uses (the same types).
using OpenSubdiv::Osd::BufferDescriptor;
using OpenSubdiv::Osd::PatchCoord;

// Osd::CpuPatchTable's place in an OpenSubdiv program:
// CpuPatchTable::Create(patchTable) for the buffer forms of EvalPatches and
// EvalPatchesFaceVarying. Unlike OpenSubdiv's it copies nothing: it refers
// to the table, which must outlive it. The caller owns it.
class CpuPatchTable {
public:
    [[nodiscard]] static CpuPatchTable* Create(const far::PatchTable* table, void* deviceContext = nullptr) {
        (void)deviceContext;
        return new CpuPatchTable(*table);
    }
    const far::PatchTable& GetPatchTable() const { return table_; }

private:
    explicit CpuPatchTable(const far::PatchTable& table) : table_(table) {}
    const far::PatchTable& table_;
};

// Throws std::invalid_argument unless a buffer of `elements` values holds
// `count` points at `desc`; `what` names the buffer in the message.
void requireFits(long long elements, const BufferDescriptor& desc, int count, const char* what);

// Thread safety: stateless. Any number of threads may evaluate the same or
// different tables at once, each into its own output buffers.
class CpuEvaluator {
public:
    // Control points from the base cage: dst[s] = sum of the stencil's weights
    // times src, over the first desc.length components, for the stencils
    // below stencils.FirstLocalPoint(); then the local points from those, in
    // dst, and the spectral caps' points (stencils.caps) from their 2-rings:
    // dst holds stencils.GetNumControlPoints() points. Stencil s is written
    // at dstDesc.offset + s * dstDesc.stride, as OpenSubdiv's evaluator
    // writes it; it computes control point s + stencils.FirstControlPoint().
    // Returns false on descriptors of different or zero length.
    // Throws std::invalid_argument:
    // - for float buffers when the table has no float weights (weightsFloat
    //   empty, as buildExportTable's);
    // - when the destination is in the source's buffer (dst == src, or
    //   overlapping) but does not put every stencil on its control point
    //   there. In place is supported:
    //   one buffer holding the base vertices at srcDesc, the destination at
    //   srcDesc.offset + FirstControlPoint() * stride with the same stride
    //   (the same offset for a table that starts with the base vertices'
    //   identity rows, which are then left as they are; OpenSubdiv's
    //   dstDesc(numBase * stride, ...) for a Far-shaped table).
    template <class REAL>
    static bool EvalStencils(const REAL* src, const BufferDescriptor& srcDesc, REAL* dst,
                             const BufferDescriptor& dstDesc, const far::StencilTable& stencils);

    // Osd::CpuEvaluator's buffer form: buffers with BindCpuBuffer() (REAL*),
    // GetNumElements() and GetNumVertices(), such as Osd::CpuVertexBuffer.
    // Also throws std::invalid_argument when the source does not hold the
    // base vertices or the destination every stencil at its descriptor.
    template <class SRC_BUFFER, class DST_BUFFER>
    static bool EvalStencils(SRC_BUFFER* srcBuffer, const BufferDescriptor& srcDesc, DST_BUFFER* dstBuffer,
                             const BufferDescriptor& dstDesc, const far::StencilTable* stencils) {
        requireFits(elementsOf(srcBuffer), srcDesc, stencils->numBaseVertices, "EvalStencils: the source");
        requireFits(elementsOf(dstBuffer), dstDesc, stencils->GetNumControlPoints(), "EvalStencils: the destination");
        return EvalStencils(srcBuffer->BindCpuBuffer(), srcDesc, dstBuffer->BindCpuBuffer(), dstDesc, *stencils);
    }

    // Limit values at patch coordinates. `src` holds every control point of
    // the table (EvalStencils output). Derivative outputs may be null; their
    // descriptors' lengths must match srcDesc.length when given. PatchCoord's
    // handle.patchIndex is the osdg2 patch index, (s, t) ptex coordinates as
    // returned by far::PatchMap.
    template <class REAL>
    static bool EvalPatches(const REAL* src, const BufferDescriptor& srcDesc, REAL* dst,
                            const BufferDescriptor& dstDesc, REAL* du, const BufferDescriptor& duDesc,
                            REAL* dv, const BufferDescriptor& dvDesc, REAL* duu,
                            const BufferDescriptor& duuDesc, REAL* duv, const BufferDescriptor& duvDesc,
                            REAL* dvv, const BufferDescriptor& dvvDesc, int numPatchCoords,
                            const PatchCoord* patchCoords, const far::PatchTable& table);
    // The same for position only, and position and first derivatives.
    template <class REAL>
    static bool EvalPatches(const REAL* src, const BufferDescriptor& srcDesc, REAL* dst,
                            const BufferDescriptor& dstDesc, int numPatchCoords, const PatchCoord* patchCoords,
                            const far::PatchTable& table) {
        const BufferDescriptor none;
        return EvalPatches<REAL>(src, srcDesc, dst, dstDesc, nullptr, none, nullptr, none, nullptr, none, nullptr, none,
                                 nullptr, none, numPatchCoords, patchCoords, table);
    }
    template <class REAL>
    static bool EvalPatches(const REAL* src, const BufferDescriptor& srcDesc, REAL* dst,
                            const BufferDescriptor& dstDesc, REAL* du, const BufferDescriptor& duDesc, REAL* dv,
                            const BufferDescriptor& dvDesc, int numPatchCoords, const PatchCoord* patchCoords,
                            const far::PatchTable& table) {
        const BufferDescriptor none;
        return EvalPatches<REAL>(src, srcDesc, dst, dstDesc, du, duDesc, dv, dvDesc, nullptr, none, nullptr, none,
                                 nullptr, none, numPatchCoords, patchCoords, table);
    }

    // Osd::CpuEvaluator's buffer forms: P; P, Du, Dv; P, Du, Dv, Duu, Duv,
    // Dvv. Buffers as EvalStencils'; `patchCoords` has BindCpuBuffer()
    // returning the PatchCoord array. Throws std::invalid_argument when the
    // source does not hold every control point of the table or an output
    // does not hold numPatchCoords points at its descriptor.
    template <class SRC_BUFFER, class DST_BUFFER, class PATCHCOORD_BUFFER>
    static bool EvalPatches(SRC_BUFFER* srcBuffer, const BufferDescriptor& srcDesc, DST_BUFFER* dstBuffer,
                            const BufferDescriptor& dstDesc, int numPatchCoords, PATCHCOORD_BUFFER* patchCoords,
                            const far::PatchTable* table) {
        requireFits(elementsOf(srcBuffer), srcDesc, table->GetNumControlPoints(), "EvalPatches: the source");
        requireFits(elementsOf(dstBuffer), dstDesc, numPatchCoords, "EvalPatches: the output");
        return EvalPatches(srcBuffer->BindCpuBuffer(), srcDesc, dstBuffer->BindCpuBuffer(), dstDesc, numPatchCoords,
                           reinterpret_cast<const PatchCoord*>(patchCoords->BindCpuBuffer()), *table);
    }
    template <class SRC_BUFFER, class DST_BUFFER, class PATCHCOORD_BUFFER>
    static bool EvalPatches(SRC_BUFFER* srcBuffer, const BufferDescriptor& srcDesc, DST_BUFFER* dstBuffer,
                            const BufferDescriptor& dstDesc, DST_BUFFER* duBuffer, const BufferDescriptor& duDesc,
                            DST_BUFFER* dvBuffer, const BufferDescriptor& dvDesc, int numPatchCoords,
                            PATCHCOORD_BUFFER* patchCoords, const far::PatchTable* table) {
        requireFits(elementsOf(srcBuffer), srcDesc, table->GetNumControlPoints(), "EvalPatches: the source");
        requireFits(elementsOf(dstBuffer), dstDesc, numPatchCoords, "EvalPatches: the output");
        requireFits(elementsOf(duBuffer), duDesc, numPatchCoords, "EvalPatches: the du output");
        requireFits(elementsOf(dvBuffer), dvDesc, numPatchCoords, "EvalPatches: the dv output");
        return EvalPatches(srcBuffer->BindCpuBuffer(), srcDesc, dstBuffer->BindCpuBuffer(), dstDesc,
                           duBuffer->BindCpuBuffer(), duDesc, dvBuffer->BindCpuBuffer(), dvDesc, numPatchCoords,
                           reinterpret_cast<const PatchCoord*>(patchCoords->BindCpuBuffer()), *table);
    }
    template <class SRC_BUFFER, class DST_BUFFER, class PATCHCOORD_BUFFER>
    static bool EvalPatches(SRC_BUFFER* srcBuffer, const BufferDescriptor& srcDesc, DST_BUFFER* dstBuffer,
                            const BufferDescriptor& dstDesc, DST_BUFFER* duBuffer, const BufferDescriptor& duDesc,
                            DST_BUFFER* dvBuffer, const BufferDescriptor& dvDesc, DST_BUFFER* duuBuffer,
                            const BufferDescriptor& duuDesc, DST_BUFFER* duvBuffer, const BufferDescriptor& duvDesc,
                            DST_BUFFER* dvvBuffer, const BufferDescriptor& dvvDesc, int numPatchCoords,
                            PATCHCOORD_BUFFER* patchCoords, const far::PatchTable* table) {
        requireFits(elementsOf(srcBuffer), srcDesc, table->GetNumControlPoints(), "EvalPatches: the source");
        DST_BUFFER* outputs[6] = {dstBuffer, duBuffer, dvBuffer, duuBuffer, duvBuffer, dvvBuffer};
        const BufferDescriptor* descriptors[6] = {&dstDesc, &duDesc, &dvDesc, &duuDesc, &duvDesc, &dvvDesc};
        for (int o = 0; o < 6; ++o) requireFits(elementsOf(outputs[o]), *descriptors[o], numPatchCoords, "EvalPatches: an output");
        return EvalPatches(srcBuffer->BindCpuBuffer(), srcDesc, dstBuffer->BindCpuBuffer(), dstDesc,
                           duBuffer->BindCpuBuffer(), duDesc, dvBuffer->BindCpuBuffer(), dvDesc,
                           duuBuffer->BindCpuBuffer(), duuDesc, duvBuffer->BindCpuBuffer(), duvDesc,
                           dvvBuffer->BindCpuBuffer(), dvvDesc, numPatchCoords,
                           reinterpret_cast<const PatchCoord*>(patchCoords->BindCpuBuffer()), *table);
    }

    // Face-varying values (Options::generateFVarTables) at patch coordinates:
    // `src` holds channel fvarChannel's values of every refinement level (as
    // Far::PrimvarRefiner::InterpolateFaceVarying writes them), evaluated by
    // OpenSubdiv's face-varying patch at the same handle and (s, t).
    // Derivative outputs may be null. Returns false on mismatched descriptors
    // or a patch index outside the table; throws std::invalid_argument for a
    // channel the table does not have.
    template <class REAL>
    static bool EvalPatchesFaceVarying(const REAL* src, const BufferDescriptor& srcDesc, REAL* dst,
                                       const BufferDescriptor& dstDesc, REAL* du, const BufferDescriptor& duDesc,
                                       REAL* dv, const BufferDescriptor& dvDesc, int numPatchCoords,
                                       const PatchCoord* patchCoords, const far::PatchTable& table, int fvarChannel = 0);
    template <class REAL>
    static bool EvalPatchesFaceVarying(const REAL* src, const BufferDescriptor& srcDesc, REAL* dst,
                                       const BufferDescriptor& dstDesc, int numPatchCoords,
                                       const PatchCoord* patchCoords, const far::PatchTable& table, int fvarChannel = 0) {
        const BufferDescriptor none;
        return EvalPatchesFaceVarying<REAL>(src, srcDesc, dst, dstDesc, nullptr, none, nullptr, none, numPatchCoords,
                                            patchCoords, table, fvarChannel);
    }
    // Osd::CpuEvaluator's buffer form (position only); throws
    // std::invalid_argument when the output is short.
    template <class SRC_BUFFER, class DST_BUFFER, class PATCHCOORD_BUFFER>
    static bool EvalPatchesFaceVarying(SRC_BUFFER* srcBuffer, const BufferDescriptor& srcDesc, DST_BUFFER* dstBuffer,
                                       const BufferDescriptor& dstDesc, int numPatchCoords,
                                       PATCHCOORD_BUFFER* patchCoords, const far::PatchTable* table,
                                       int fvarChannel = 0) {
        requireFits(elementsOf(dstBuffer), dstDesc, numPatchCoords, "EvalPatchesFaceVarying: the output");
        return EvalPatchesFaceVarying(srcBuffer->BindCpuBuffer(), srcDesc, dstBuffer->BindCpuBuffer(), dstDesc,
                                      numPatchCoords, reinterpret_cast<const PatchCoord*>(patchCoords->BindCpuBuffer()),
                                      *table, fvarChannel);
    }

    // The buffer forms with a CpuPatchTable, as OpenSubdiv's programs call them.
    template <class SRC_BUFFER, class DST_BUFFER, class PATCHCOORD_BUFFER>
    static bool EvalPatches(SRC_BUFFER* srcBuffer, const BufferDescriptor& srcDesc, DST_BUFFER* dstBuffer,
                            const BufferDescriptor& dstDesc, int numPatchCoords, PATCHCOORD_BUFFER* patchCoords,
                            const CpuPatchTable* table) {
        return EvalPatches(srcBuffer, srcDesc, dstBuffer, dstDesc, numPatchCoords, patchCoords, &table->GetPatchTable());
    }
    template <class SRC_BUFFER, class DST_BUFFER, class PATCHCOORD_BUFFER>
    static bool EvalPatches(SRC_BUFFER* srcBuffer, const BufferDescriptor& srcDesc, DST_BUFFER* dstBuffer,
                            const BufferDescriptor& dstDesc, DST_BUFFER* duBuffer, const BufferDescriptor& duDesc,
                            DST_BUFFER* dvBuffer, const BufferDescriptor& dvDesc, int numPatchCoords,
                            PATCHCOORD_BUFFER* patchCoords, const CpuPatchTable* table) {
        return EvalPatches(srcBuffer, srcDesc, dstBuffer, dstDesc, duBuffer, duDesc, dvBuffer, dvDesc, numPatchCoords,
                           patchCoords, &table->GetPatchTable());
    }
    template <class SRC_BUFFER, class DST_BUFFER, class PATCHCOORD_BUFFER>
    static bool EvalPatchesFaceVarying(SRC_BUFFER* srcBuffer, const BufferDescriptor& srcDesc, DST_BUFFER* dstBuffer,
                                       const BufferDescriptor& dstDesc, int numPatchCoords,
                                       PATCHCOORD_BUFFER* patchCoords, const CpuPatchTable* table,
                                       int fvarChannel = 0) {
        return EvalPatchesFaceVarying(srcBuffer, srcDesc, dstBuffer, dstDesc, numPatchCoords, patchCoords,
                                      &table->GetPatchTable(), fvarChannel);
    }

private:
    template <class BUFFER>
    static long long elementsOf(BUFFER* buffer) {
        return static_cast<long long>(buffer->GetNumVertices()) * buffer->GetNumElements();
    }
};

// Position and derivatives at one point of a surface (double).
struct LimitSample {
    Eigen::Vector3d position, du, dv, duu, duv, dvv;
};

// Differential geometry of a sample: unit normal du x dv / |du x dv|, mean
// curvature H = (k1 + k2)/2 and Gaussian K = k1 k2 with respect to that
// normal, principal curvatures k1 >= k2 and their unit directions in space.
struct Curvature {
    Eigen::Vector3d normal;
    double mean = 0, gaussian = 0, kMax = 0, kMin = 0;
    Eigen::Vector3d directionMax, directionMin;
};
Curvature curvatureOf(const LimitSample& sample);
// The same without the principal directions (left zero): closed forms only.
Curvature curvatureValuesOf(const LimitSample& sample);

// Convenience for the command line and tests: control points of `table` from
// base positions, and limit samples at (patch, ptex u, v) locations.
std::vector<Eigen::Vector3d> controlPoints(const far::PatchTable& table,
                                           const std::vector<Eigen::Vector3d>& basePositions);
LimitSample evaluate(const far::PatchTable& table, const std::vector<Eigen::Vector3d>& controlPoints, int patch,
                     double u, double v);
// The same from the patch's own control points (GetPatch(patch).numControlPoints of them, in order).
LimitSample evaluatePatch(const far::PatchTable& table, int patch, const Eigen::Vector3d* patchPoints, double u,
                          double v);
// The patch's control points relative to `origin`, straight from the base cage:
// sum_k w_k (base_k - origin), through both stages, summed in long double and returned in Real
// (double, or long double for the continuity measurement). Affine invariance
// makes this exact, and it keeps the rounding at the scale of the patch (with
// an origin near it) for small features far from the origin.
template <class Real = double>
std::vector<Eigen::Matrix<Real, 3, 1>> patchPointsRelativeTo(const far::PatchTable& table, int patch,
                                                             const std::vector<Eigen::Vector3d>& basePositions,
                                                             const Eigen::Vector3d& origin);
// A BisepticModes patch's 64 Bezier points from its mode points (points[0 ..
// numControlPoints), as patchPointsRelativeTo returns them): point r = sum_b
// phase_b points[64 b + r] (far::PatchTable::GetModePhases), Loop 2004 Sec. 11.
// Any other patch: its first 64 (or fewer) points copied.
template <class Real>
void instantiatePatch(const far::PatchTable& table, int patch, const Eigen::Matrix<Real, 3, 1>* points,
                      Eigen::Matrix<Real, 3, 1>* spatial);
// The same into points[0 .. numControlPoints) without allocating (Real = double).
template <class Real>
void patchPointsRelativeTo(const far::PatchTable& table, int patch, const std::vector<Eigen::Vector3d>& basePositions,
                           const Eigen::Vector3d& origin, Eigen::Matrix<Real, 3, 1>* points);

}  // namespace osdg2::osd
