{
    const volScalarField rAU(1.0/UEqn.A());
    const surfaceScalarField rAUf("rAUf", fvc::interpolate(rAU));
    volVectorField HbyA(constrainHbyA(rAU*UEqn.H(), U, p));
    surfaceScalarField phiHbyA("phiHbyA", epsf*fvc::flux(HbyA));
    // Laplacian coefficient of p: eps_f^2 rAU_f / rho
    const surfaceScalarField Dp("Dp", sqr(epsf)*rAUf/rho);

    // fixedFluxPressure: the boundary gradient that makes the flux equal the prescribed one.
    // HbyA's boundary value is constrained to U_b, which would carry no momentum balance to the
    // face and give snGrad(p) = 0 (measured: inlet pressure low by half a cell's drop). So the
    // face's phiHbyA is taken from the adjacent cell's HbyA, where drag and gravity act, and
    // the pressure gradient then supplies the difference to the prescribed flux.
    {
        volScalarField::Boundary& pbf = p.boundaryFieldRef();
        surfaceScalarField::Boundary& phiHbyAbf = phiHbyA.boundaryFieldRef();
        forAll(pbf, patchi)
        {
            if (isA<fixedFluxPressureFvPatchScalarField>(pbf[patchi]))
            {
                const fvsPatchScalarField& ef = epsf.boundaryField()[patchi];
                const fvPatchVectorField& Ub = U.boundaryField()[patchi];
                const vectorField& Sf = mesh.Sf().boundaryField()[patchi];
                const scalarField& magSf = mesh.magSf().boundaryField()[patchi];
                phiHbyAbf[patchi] = ef*(HbyA.boundaryField()[patchi].patchInternalField() & Sf);
                refCast<fixedFluxPressureFvPatchScalarField>(pbf[patchi]).updateSnGrad
                (
                    (phiHbyA.boundaryField()[patchi] - ef*(Ub & Sf))
                   /(magSf*Dp.boundaryField()[patchi])
                );
            }
        }
    }

    while (pimple.correctNonOrthogonal())
    {
        fvScalarMatrix pEqn
        (
            voidageRateInContinuity
          ? fvm::laplacian(Dp, p) == fvc::div(phiHbyA) + fvc::ddt(eps)
          : fvm::laplacian(Dp, p) == fvc::div(phiHbyA)
        );
        pEqn.setReference(pRefCell, pRefValue);
        pEqn.solve(mesh.solver(p.select(pimple.finalInnerIter())));

        if (pimple.finalNonOrthogonalIter())
        {
            phi = phiHbyA - pEqn.flux();
        }
    }

    // Continuity error: d(eps)/dt + div(phi) per cell, volume-weighted
    {
        const volScalarField contErr(fvc::ddt(eps) + fvc::div(phi));
        Info<< "continuity error: sum local = "
            << runTime.deltaTValue()*mag(contErr)().weightedAverage(mesh.V()).value() << endl;
    }

    U = HbyA - rAU*eps*fvc::grad(p)/rho;
    U.correctBoundaryConditions();
}
