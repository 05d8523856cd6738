//! The binary of MotherSubmarine.fmu.
uuv_fmi::export_fmi2!(uuv_fmi::models::MotherSubmarine);
