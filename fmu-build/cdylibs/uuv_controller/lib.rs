//! The binary of UuvController.fmu.
uuv_fmi::export_fmi2!(uuv_fmi::models::UuvController);
