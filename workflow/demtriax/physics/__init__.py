"""The laws, one per module, each a small function that tests call directly: the time step
(timestep), the grading (psd) and the packing (sample), the stationarity of a preparation
(preparation), the bulk-modulus method's K_f (bm), the contact law as the plugin evaluates
it (contact_law), crushing (crushing), and the contact and overlap distributions
(distributions).  Imports demtriax.core and demtriax.styles.
"""
