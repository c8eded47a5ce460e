Info<< "Reading transportProperties\n" << endl;
IOdictionary transportProperties
(
    IOobject("transportProperties", runTime.constant(), mesh, IOobject::MUST_READ, IOobject::NO_WRITE)
);
const dimensionedScalar rho("rho", dimDensity, transportProperties.get<scalar>("rho"));
const dimensionedScalar nu("nu", dimViscosity, transportProperties.get<scalar>("nu"));
if (rho.value() <= 0 || nu.value() <= 0)
{
    FatalIOErrorInFunction(transportProperties)
        << "rho = " << rho.value() << ", nu = " << nu.value() << ": both must be > 0"
        << exit(FatalIOError);
}

#include "readGravitationalAcceleration.H"

IOdictionary couplingProperties
(
    IOobject("couplingProperties", runTime.constant(), mesh, IOobject::MUST_READ, IOobject::NO_WRITE)
);
const word exchangeMode(couplingProperties.get<word>("exchange"));
if (exchangeMode != "none" && exchangeMode != "uniformRate" && exchangeMode != "coupled")
{
    FatalIOErrorInFunction(couplingProperties)
        << "exchange = " << exchangeMode
        << ": allowed: none, uniformRate, coupled"
        << exit(FatalIOError);
}
const scalar epsRate
(
    exchangeMode == "uniformRate" ? couplingProperties.get<scalar>("epsRate") : 0.0
);
// d(eps_g)/dt in continuity (Model A): on by default; `voidageRateInContinuity false` drops
// it, for the measured study of what it does (scripts/study_voidage_rate.sh, docs/openfoam.md).
const bool voidageRateInContinuity
(
    couplingProperties.getOrDefault<bool>("voidageRateInContinuity", true)
);
if (!voidageRateInContinuity)
{
    Info<< "couplingProperties: voidageRateInContinuity false: continuity WITHOUT d(eps_g)/dt"
        << " (gas volume not conserved where the voidage changes)" << endl;
}

Info<< "Reading fields p, U, eps_g, beta, beta_up\n" << endl;
volScalarField p
(
    IOobject("p", runTime.timeName(), mesh, IOobject::MUST_READ, IOobject::AUTO_WRITE), mesh
);
volVectorField U
(
    IOobject("U", runTime.timeName(), mesh, IOobject::MUST_READ, IOobject::AUTO_WRITE), mesh
);
volScalarField eps
(
    IOobject("eps_g", runTime.timeName(), mesh, IOobject::MUST_READ, IOobject::AUTO_WRITE), mesh
);
volScalarField beta
(
    IOobject("beta", runTime.timeName(), mesh, IOobject::MUST_READ, IOobject::AUTO_WRITE), mesh
);
volVectorField betaUp
(
    IOobject("beta_up", runTime.timeName(), mesh, IOobject::MUST_READ, IOobject::AUTO_WRITE), mesh
);
{
    const scalar emin = gMin(eps.primitiveField()), emax = gMax(eps.primitiveField());
    if (emin <= 0 || emax > 1 + SMALL)
    {
        FatalErrorInFunction
            << "eps_g ranges over [" << emin << ", " << emax << "]: allowed (0, 1]"
            << exit(FatalError);
    }
    if (gMin(beta.primitiveField()) < 0)
    {
        FatalErrorInFunction << "beta has negative values: allowed >= 0" << exit(FatalError);
    }
}

surfaceScalarField epsf("eps_gf", fvc::interpolate(eps));
surfaceScalarField phi
(
    IOobject("phi", runTime.timeName(), mesh, IOobject::READ_IF_PRESENT, IOobject::AUTO_WRITE),
    epsf*fvc::flux(U)
);

label pRefCell = 0;
scalar pRefValue = 0;
setRefCell(p, pimple.dict(), pRefCell, pRefValue);
mesh.setFluxRequired(p.name());

// Superficial-velocity inlets: patch name -> U_s(t) (m/s), a Function1 of time: a bare
// vector is constant, `table ((t0 U0) (t1 U1) ...)` is piecewise linear and clamped outside
// (generate_case.py writes it from the scene's [fluid.inlet_ramp]).
labelList superficialPatches;
PtrList<Function1<vector>> superficialVelocity;
{
    const dictionary& sd = couplingProperties.subDict("superficialInlets");
    for (const word& name : sd.toc())
    {
        const label patchi = mesh.boundaryMesh().findPatchID(name);
        if (patchi < 0)
        {
            FatalIOErrorInFunction(couplingProperties)
                << "superficialInlets: no patch named " << name << exit(FatalIOError);
        }
        superficialPatches.append(patchi);
        superficialVelocity.append(Function1<vector>::New(name, sd));
    }
}
