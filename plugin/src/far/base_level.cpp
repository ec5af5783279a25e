// An independent copy of a refiner's base level (TopologyRefinerFactory
// specialization), and the refiner the builder refines adaptively.
#include "patch_table_builder.h"

#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>

#include <algorithm>
#include <stdexcept>

namespace osdg2::far {
namespace {

using Index = Far::Index;

// An independent copy of a refiner's base level with its full topology (every
// relation, local index and tag copied as it is), so that OpenSubdiv skips
// rebuilding edges and orderings from the face-vertices: on a 1M-face cage
// that rebuild costs more than the adaptive refinement itself. The factory's
// specializations follow, outside this namespace.
struct BaseLevelSource {
    const Far::TopologyLevel& level;
};

}  // namespace
}  // namespace osdg2::far

namespace OpenSubdiv {
namespace OPENSUBDIV_VERSION {
namespace Far {

using osdg2::far::BaseLevelSource;

template <>
bool TopologyRefinerFactory<BaseLevelSource>::resizeComponentTopology(TopologyRefiner& refiner,
                                                                      const BaseLevelSource& source) {
    const TopologyLevel& level = source.level;
    setNumBaseVertices(refiner, level.GetNumVertices());
    setNumBaseFaces(refiner, level.GetNumFaces());
    setNumBaseEdges(refiner, level.GetNumEdges());
    for (Index f = 0; f < level.GetNumFaces(); ++f) setNumBaseFaceVertices(refiner, f, level.GetFaceVertices(f).size());
    for (Index e = 0; e < level.GetNumEdges(); ++e) setNumBaseEdgeFaces(refiner, e, level.GetEdgeFaces(e).size());
    for (Index v = 0; v < level.GetNumVertices(); ++v) {
        setNumBaseVertexFaces(refiner, v, level.GetVertexFaces(v).size());
        setNumBaseVertexEdges(refiner, v, level.GetVertexEdges(v).size());
    }
    return true;
}

template <>
bool TopologyRefinerFactory<BaseLevelSource>::assignComponentTopology(TopologyRefiner& refiner,
                                                                      const BaseLevelSource& source) {
    const TopologyLevel& level = source.level;
    auto copy = [](auto from, auto to) { std::copy(from.begin(), from.end(), to.begin()); };
    for (Index f = 0; f < level.GetNumFaces(); ++f) {
        copy(level.GetFaceVertices(f), getBaseFaceVertices(refiner, f));
        copy(level.GetFaceEdges(f), getBaseFaceEdges(refiner, f));
    }
    for (Index e = 0; e < level.GetNumEdges(); ++e) {
        copy(level.GetEdgeVertices(e), getBaseEdgeVertices(refiner, e));
        copy(level.GetEdgeFaces(e), getBaseEdgeFaces(refiner, e));
        copy(level.GetEdgeFaceLocalIndices(e), getBaseEdgeFaceLocalIndices(refiner, e));
        if (level.IsEdgeNonManifold(e)) setBaseEdgeNonManifold(refiner, e, true);
    }
    for (Index v = 0; v < level.GetNumVertices(); ++v) {
        copy(level.GetVertexFaces(v), getBaseVertexFaces(refiner, v));
        copy(level.GetVertexEdges(v), getBaseVertexEdges(refiner, v));
        copy(level.GetVertexFaceLocalIndices(v), getBaseVertexFaceLocalIndices(refiner, v));
        copy(level.GetVertexEdgeLocalIndices(v), getBaseVertexEdgeLocalIndices(refiner, v));
        if (level.IsVertexNonManifold(v)) setBaseVertexNonManifold(refiner, v, true);
    }
    return true;
}

template <>
bool TopologyRefinerFactory<BaseLevelSource>::assignComponentTags(TopologyRefiner& refiner,
                                                                  const BaseLevelSource& source) {
    const TopologyLevel& level = source.level;
    for (Index e = 0; e < level.GetNumEdges(); ++e)
        if (level.GetEdgeSharpness(e) > 0.0f) setBaseEdgeSharpness(refiner, e, level.GetEdgeSharpness(e));
    for (Index v = 0; v < level.GetNumVertices(); ++v)
        if (level.GetVertexSharpness(v) > 0.0f) setBaseVertexSharpness(refiner, v, level.GetVertexSharpness(v));
    for (Index f = 0; f < level.GetNumFaces(); ++f)
        if (level.IsFaceHole(f)) setBaseFaceHole(refiner, f, true);
    return true;
}

template <>
bool TopologyRefinerFactory<BaseLevelSource>::assignFaceVaryingTopology(TopologyRefiner&, const BaseLevelSource&) {
    return true;
}

template <>
void TopologyRefinerFactory<BaseLevelSource>::reportInvalidTopology(TopologyError, const char*,
                                                                    const BaseLevelSource&) {}

}  // namespace Far
}  // namespace OPENSUBDIV_VERSION
}  // namespace OpenSubdiv

namespace osdg2::far {

// A refiner to refine adaptively: an independent copy of the base level when
// the table keeps it (TopologyRefinerFactory's copy constructor shares the
// base level with its source, which would tie the table's lifetime to the
// caller's refiner), else that shared copy, used during construction only
// (refinement leaves the shared base level as it is).
std::unique_ptr<Far::TopologyRefiner> refinerToRefine(const Far::TopologyRefiner& source, bool independent) {
    std::unique_ptr<Far::TopologyRefiner> copy;
    if (independent) {
        using Factory = Far::TopologyRefinerFactory<BaseLevelSource>;
        copy.reset(Factory::Create(BaseLevelSource{source.GetLevel(0)},
                                   Factory::Options(source.GetSchemeType(), source.GetSchemeOptions())));
    } else {
        copy.reset(Far::TopologyRefinerFactory<Far::TopologyDescriptor>::Create(source));
    }
    if (!copy) throw std::runtime_error("OpenSubdiv could not copy the base level");
    return copy;
}

}  // namespace osdg2::far
