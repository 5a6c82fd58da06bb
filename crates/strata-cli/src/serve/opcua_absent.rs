//! `strata serve --opcua` in a build without the `opcua` feature: the flag is refused with
//! how to get it (the OPC UA stack, async-opcua on tokio, is some 180 crates more to build).

use strata::online::OnlineController;

use super::SharedPlant;
use super::opcua_settings::Settings;
use crate::error::CliError;

/// Never built: [`Prepared::new`] refuses.
pub(super) enum Prepared {}

/// Never running.
pub(super) enum Running {}

impl Prepared {
    /// Refuses `--opcua`: this build has no OPC UA server.
    pub(super) fn new(
        settings: &Settings,
        _allow_remote: bool,
        _online: &OnlineController,
    ) -> Result<Self, CliError> {
        Err(CliError::Serve {
            message: format!(
                "--opcua {}: this strata was built without OPC UA; accepted: --listen (the line \
                 protocol), or a build with the opcua feature (cargo install --path \
                 crates/strata-cli --features opcua)",
                settings.address
            ),
        })
    }

    pub(super) fn start(self, _plant: SharedPlant) -> Result<Running, CliError> {
        match self {}
    }
}

impl Running {
    pub(super) fn wait(self) -> Result<(), CliError> {
        match self {}
    }
}
