// osdg2 export (HLSL): the dispatch parameters of the compute shaders: a
// push constant block for SPIR-V (DXC defines __spirv__; with glslang's HLSL
// front end define OSDG2_SPIRV), a constant buffer at b0 for Direct3D.
// Item i = id.x + id.y * rowLength of count items.
struct Osdg2Dispatch {
    uint count;
    uint rowLength;
    int samples;  // the tessellation shaders' N
    uint flags;
};
#if defined(__spirv__) || defined(OSDG2_SPIRV)
[[vk::push_constant]] ConstantBuffer<Osdg2Dispatch> osdg2Dispatch;
#else
ConstantBuffer<Osdg2Dispatch> osdg2Dispatch : register(b0);
#endif
