// opensubdiv.cpp ported to osdg2: only include lines, the namespaces of the
// replaced names and the end-cap option differ (README: the diff). The
// same output, with G2 caps in place of Gregory end caps.
#include "obj.h"

#include <osdg2/far/patch_table.h>
#include <osdg2/far/stencil_table_factory.h>
#include <osdg2/osd/cpu_evaluator.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/ptexIndices.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/osd/cpuVertexBuffer.h>

#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

using namespace OpenSubdiv;

struct UV {
    float u, v;
    void Clear(void* = nullptr) { u = v = 0.0f; }
    void AddWithWeight(const UV& source, float weight) {
        u += weight * source.u;
        v += weight * source.v;
    }
};

struct PatchCoordBuffer {
    std::vector<Osd::PatchCoord> coords;
    Osd::PatchCoord* BindCpuBuffer() { return coords.data(); }
};

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: %s MESH.obj [POINTS]\n", argv[0]);
        return 2;
    }
    ObjMesh mesh;
    if (const std::string error = readObj(argv[1], mesh); !error.empty()) {
        std::fprintf(stderr, "%s\n", error.c_str());
        return 1;
    }
    const int numPoints = argc > 2 ? std::atoi(argv[2]) : 1000;

    Far::TopologyDescriptor descriptor;
    descriptor.numVertices = static_cast<int>(mesh.positions.size() / 3);
    descriptor.numFaces = static_cast<int>(mesh.faceVertexCounts.size());
    descriptor.numVertsPerFace = mesh.faceVertexCounts.data();
    descriptor.vertIndicesPerFace = mesh.faceVertexIndices.data();
    Far::TopologyDescriptor::FVarChannel uvChannel;
    uvChannel.numValues = static_cast<int>(mesh.uvs.size() / 2);
    uvChannel.valueIndices = mesh.faceUvIndices.data();
    descriptor.numFVarChannels = 1;
    descriptor.fvarChannels = &uvChannel;
    Sdc::Options sdcOptions;
    sdcOptions.SetVtxBoundaryInterpolation(Sdc::Options::VTX_BOUNDARY_EDGE_ONLY);
    sdcOptions.SetFVarLinearInterpolation(Sdc::Options::FVAR_LINEAR_ALL);
    Far::TopologyRefiner* refiner = Far::TopologyRefinerFactory<Far::TopologyDescriptor>::Create(
        descriptor, Far::TopologyRefinerFactory<Far::TopologyDescriptor>::Options(Sdc::SCHEME_CATMARK, sdcOptions));

    const int maxLevel = 3;
    osdg2::far::PatchTableFactory::Options patchOptions(maxLevel);
    patchOptions.SetEndCapType(osdg2::far::PatchTableFactory::Options::ENDCAP_G2);
    patchOptions.useInfSharpPatch = true;
    patchOptions.generateFVarTables = true;
    refiner->RefineAdaptive(patchOptions.GetRefineAdaptiveOptions());
    osdg2::far::PatchTable const* patchTable = osdg2::far::PatchTableFactory::Create(*refiner, patchOptions);

    // Every control point: the refined vertices, then the end caps' local points.
    osdg2::far::StencilTableFactory::Options stencilOptions;
    stencilOptions.generateOffsets = true;
    stencilOptions.generateIntermediateLevels = true;
    osdg2::far::StencilTable const* vertexStencils = osdg2::far::StencilTableFactory::Create(*refiner, stencilOptions);
    if (osdg2::far::StencilTable const* localPoints = patchTable->GetLocalPointStencilTable()) {
        osdg2::far::StencilTable const* combined =
            osdg2::far::StencilTableFactory::AppendLocalPointStencilTable(*refiner, vertexStencils, localPoints);
        delete vertexStencils;
        vertexStencils = combined;
    }
    const int numCoarse = refiner->GetLevel(0).GetNumVertices();
    Osd::CpuVertexBuffer* vertexBuffer = Osd::CpuVertexBuffer::Create(3, numCoarse + vertexStencils->GetNumStencils());
    vertexBuffer->UpdateData(mesh.positions.data(), 0, numCoarse);
    const Osd::BufferDescriptor srcDesc(0, 3, 3), dstDesc(numCoarse * 3, 3, 3);
    osdg2::osd::CpuEvaluator::EvalStencils(vertexBuffer, srcDesc, vertexBuffer, dstDesc, vertexStencils);

    // Texture coordinates of every level (linear face-varying patches have no local points).
    std::vector<UV> uvs(refiner->GetNumFVarValuesTotal(0));
    for (int k = 0; k < uvChannel.numValues; ++k) uvs[k] = {mesh.uvs[2 * k], mesh.uvs[2 * k + 1]};
    Far::PrimvarRefiner primvarRefiner(*refiner);
    UV* source = uvs.data();
    for (int level = 1; level <= refiner->GetMaxLevel(); ++level) {
        UV* destination = source + refiner->GetLevel(level - 1).GetNumFVarValues(0);
        primvarRefiner.InterpolateFaceVarying(level, source, destination, 0);
        source = destination;
    }
    Osd::CpuVertexBuffer* uvBuffer = Osd::CpuVertexBuffer::Create(2, static_cast<int>(uvs.size()));
    uvBuffer->UpdateData(&uvs[0].u, 0, static_cast<int>(uvs.size()));

    // Random points on the surface.
    osdg2::far::PatchMap patchMap(*patchTable);
    const int numPtexFaces = Far::PtexIndices(*refiner).GetNumFaces();
    std::mt19937 random(1);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    PatchCoordBuffer patchCoords;
    std::vector<int> faces, sizes;
    while (static_cast<int>(patchCoords.coords.size()) < numPoints) {
        const int face = std::min(static_cast<int>(unit(random) * numPtexFaces), numPtexFaces - 1);
        const float u = unit(random), v = unit(random);
        osdg2::far::PatchTable::PatchHandle const* handle = patchMap.FindPatch(face, u, v);
        if (!handle) continue;
        patchCoords.coords.push_back(Osd::PatchCoord(*handle, u, v));
        faces.push_back(face);
        sizes.push_back(patchTable->GetPatchVertices(*handle).size());
    }

    osdg2::osd::CpuPatchTable* cpuPatchTable = osdg2::osd::CpuPatchTable::Create(patchTable);
    Osd::CpuVertexBuffer* positions = Osd::CpuVertexBuffer::Create(3, numPoints);
    Osd::CpuVertexBuffer* du = Osd::CpuVertexBuffer::Create(3, numPoints);
    Osd::CpuVertexBuffer* dv = Osd::CpuVertexBuffer::Create(3, numPoints);
    Osd::CpuVertexBuffer* uvOut = Osd::CpuVertexBuffer::Create(2, numPoints);
    const Osd::BufferDescriptor pointDesc(0, 3, 3), uvDesc(0, 2, 2);
    osdg2::osd::CpuEvaluator::EvalPatches(vertexBuffer, srcDesc, positions, pointDesc, du, pointDesc, dv, pointDesc, numPoints,
                                   &patchCoords, cpuPatchTable);
    osdg2::osd::CpuEvaluator::EvalPatchesFaceVarying(uvBuffer, uvDesc, uvOut, uvDesc, numPoints, &patchCoords, cpuPatchTable, 0);

    for (int i = 0; i < numPoints; ++i) {
        const float* p = positions->BindCpuBuffer() + 3 * i;
        const float* a = du->BindCpuBuffer() + 3 * i;
        const float* b = dv->BindCpuBuffer() + 3 * i;
        const float* t = uvOut->BindCpuBuffer() + 2 * i;
        std::printf("%d %.9g %.9g %d %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n", faces[i],
                    patchCoords.coords[i].s, patchCoords.coords[i].t, sizes[i], p[0], p[1], p[2], a[0], a[1], a[2],
                    b[0], b[1], b[2], t[0], t[1]);
    }
    delete positions;
    delete du;
    delete dv;
    delete uvOut;
    delete cpuPatchTable;
    delete uvBuffer;
    delete vertexBuffer;
    delete vertexStencils;
    delete patchTable;
    delete refiner;
    return 0;
}
