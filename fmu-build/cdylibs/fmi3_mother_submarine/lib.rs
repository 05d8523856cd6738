//! The binary of the FMI 3.0 MotherSubmarine.fmu.
uuv_fmi::export_fmi3!(uuv_fmi::models::MotherSubmarine);
