//! Phase (b), from the hover point to touchdown (paper Sect. 3.2): the predictive bang-off-bang
//! guidance of the main engine and the side jets ([`bang_off_bang`]), and with a landing site
//! the reference horizontal velocity of its hold and the hover towards it ([`site_hold`],
//! model §13.5).

pub mod bang_off_bang;
pub mod site_hold;
