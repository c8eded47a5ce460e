/*---------------------------------------------------------------------------*\
    couplingBlocks.H - the `blocks` entry of system/couplingGrid, read and checked once for
    every program that uses it (jetbedDecompose, which decomposes the case by it, and
    jetbedFoam, whose processors each exchange their own block with a DEM rank):

        blocks
        {
            x       (0 4 8);     // the layer bounds along x: 2 blocks, layers [0, 4) and [4, 8)
            y       (0 40);      // not cut along y
            z       (0 2 4);     // 2 blocks along z
        }

    A grid of Px x Py x Pz boxes (one more bound than boxes along each axis); box
    b = ix + Px (iy + Py iz) holds the cells whose layers lie in [x[ix], x[ix+1]) and so on,
    as the DEM ranks number their boxes. Slabs are the grid cut along one axis. Written by
    openfoam_case/generate_case.py --blocks (docs/mpi.md, "Pairing").
\*---------------------------------------------------------------------------*/

#ifndef couplingBlocks_H
#define couplingBlocks_H

#include "dictionary.H"
#include "labelList.H"

namespace jetbed
{

//- The boxes of a coupling grid: the layer bounds along each axis.
struct CouplingBlocks
{
    Foam::labelList cuts[3];

    //- Boxes along axis d.
    Foam::label shape(const int d) const { return cuts[d].size() - 1; }

    //- Boxes in all.
    Foam::label count() const { return shape(0)*shape(1)*shape(2); }

    //- Index of box b along axis d.
    Foam::label along(const Foam::label b, const int d) const
    {
        return d == 0 ? b % shape(0) : d == 1 ? (b/shape(0)) % shape(1) : b/(shape(0)*shape(1));
    }

    //- First layer of box b along axis d.
    Foam::label lo(const Foam::label b, const int d) const { return cuts[d][along(b, d)]; }

    //- One past the last layer of box b along axis d.
    Foam::label hi(const Foam::label b, const int d) const { return cuts[d][along(b, d) + 1]; }
};

//- The `blocks` sub-dictionary `blocks` of a grid of `cells` cells per axis, checked: along
//  each axis x, y, z a list of layer bounds rising from 0 to the grid's cells along it (at
//  least two entries). Anything else is a fatal error naming the entry and what is allowed.
inline CouplingBlocks readCouplingBlocks(const Foam::dictionary& blocks, const Foam::label cells[3])
{
    using namespace Foam;
    CouplingBlocks b;
    const char* names[3] = {"x", "y", "z"};
    for (int d = 0; d < 3; ++d)
    {
        b.cuts[d] = blocks.get<labelList>(names[d]);
        const labelList& c = b.cuts[d];
        bool ordered = c.size() >= 2 && c.first() == 0 && c.last() == cells[d];
        for (label k = 0; ordered && k + 1 < c.size(); ++k) ordered = c[k] < c[k + 1];
        if (!ordered)
        {
            FatalIOErrorInFunction(blocks)
                << names[d] << " " << c << ": allowed a rising list of layer bounds from 0 to the"
                << " grid's " << cells[d] << " layers along " << names[d] << " (at least two entries)"
                << exit(FatalIOError);
        }
    }
    return b;
}

} // namespace jetbed

#endif
