//! Rigid structures (ship bow, cylinder, cone, sphere).
