//! Typed ids: transparent newtypes indexing dense `Vec`s fixed during a run.

macro_rules! typed_id {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
        #[repr(transparent)]
        pub struct $name(pub u32);

        impl $name {
            /// The id as an index into its dense `Vec`.
            #[inline]
            pub fn idx(self) -> usize {
                self.0 as usize
            }
        }
    };
}

typed_id!(
    /// A robot.
    RobotId
);
typed_id!(
    /// A bucket (shelf of letters).
    BucketId
);
typed_id!(
    /// A station, word or letter; word stations come first.
    StationId
);
typed_id!(
    /// A waypoint of the layout graph.
    NodeId
);
typed_id!(
    /// A letter request: one letter slot of an open word.
    RequestId
);
