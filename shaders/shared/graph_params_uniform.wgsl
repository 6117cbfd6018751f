// shared/graph_params as a uniform buffer, for graphs whose slots fit in one: what the app's
// stages read where they can. On llvmpipe every read of a storage buffer is a load per lane
// with its bounds test, a uniform's one load for all lanes: the density of graphs/cascades.ron
// at 96 x 256 x 96 took 97-158 ms instead of 570-590 ms.

@group(1) @binding(0) var<uniform> graph_params: GraphParams;
