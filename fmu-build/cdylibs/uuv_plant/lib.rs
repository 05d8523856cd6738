//! The binary of UuvPlant.fmu.
uuv_fmi::export_fmi2!(uuv_fmi::models::UuvPlant);
