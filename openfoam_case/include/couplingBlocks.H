/*---------------------------------------------------------------------------*\
    couplingBlocks.H - the `blocks` entry of system/couplingGrid, read and checked once for
    every program that uses it (jetbedDecompose, which decomposes the case by it, and
    jetbedFoam, whose processors each exchange their own block with a DEM rank):

        blocks
        {
            axis    0;           // 0 = x, 1 = y, 2 = z: the axis the blocks are cut along
            layers  (0 4 8);     // block b holds the grid layers [layers[b], layers[b+1])
        }

    written by openfoam_case/generate_case.py --blocks (docs/mpi.md, "Pairing").
\*---------------------------------------------------------------------------*/

#ifndef couplingBlocks_H
#define couplingBlocks_H

#include "dictionary.H"
#include "labelList.H"

namespace jetbed
{

//- The blocks of a coupling grid: the cut axis and the layer bounds (one more than blocks).
struct CouplingBlocks
{
    Foam::label axis;
    Foam::labelList layers;

    Foam::label count() const { return layers.size() - 1; }
};

//- The `blocks` sub-dictionary `blocks` of a grid of `cells` cells per axis, checked: axis
//  0, 1 or 2 and layers rising from 0 to the grid's cells along it (at least one block).
//  Anything else is a fatal error naming the entry and what is allowed.
inline CouplingBlocks readCouplingBlocks(const Foam::dictionary& blocks, const Foam::label cells[3])
{
    using namespace Foam;
    CouplingBlocks b{blocks.get<label>("axis"), blocks.get<labelList>("layers")};
    if (b.axis < 0 || b.axis > 2)
    {
        FatalIOErrorInFunction(blocks)
            << "axis " << b.axis << ": allowed 0 (x), 1 (y) or 2 (z)" << exit(FatalIOError);
    }
    bool ordered = b.count() >= 1 && b.layers.first() == 0 && b.layers.last() == cells[b.axis];
    for (label k = 0; ordered && k < b.count(); ++k) ordered = b.layers[k] < b.layers[k + 1];
    if (!ordered)
    {
        FatalIOErrorInFunction(blocks)
            << "layers " << b.layers << ": allowed a rising list from 0 to the grid's "
            << cells[b.axis] << " layers along axis " << b.axis << " (at least two entries)"
            << exit(FatalIOError);
    }
    return b;
}

} // namespace jetbed

#endif
