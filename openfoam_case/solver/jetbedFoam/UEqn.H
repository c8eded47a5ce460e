// Momentum divided by rho; drag semi-implicit (beta/rho on the diagonal).
fvVectorMatrix UEqn
(
    fvm::ddt(eps, U)
  + fvm::div(phi, U)
  - fvm::laplacian(eps*nu, U)
  - fvc::div((eps*nu)*dev2(T(fvc::grad(U))))
  + fvm::Sp(beta/rho, U)
 ==
    betaUp/rho
  + eps*g
);
UEqn.relax();

if (pimple.momentumPredictor())
{
    solve(UEqn == -eps*fvc::grad(p)/rho);
}
