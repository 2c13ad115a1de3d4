//! Leaderboards: verified submission, integrity of the stored files, reproduction of
//! entries from their recipes, schema evolution (figures a board predates), the trust
//! promises (signed levels, all-or-nothing writes, the task binding), and the rendered
//! page in a real browser.

mod comparisons;
mod html;
mod integrity;
mod reproduce;
mod schema;
mod submit;
mod support;
mod trust;
